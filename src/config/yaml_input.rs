//! Reading a YAML file a user names (`--config`, `--params-file`) with bounds, before the YAML
//! parser sees it.
//!
//! A config is a few kilobytes nested three levels deep. Without bounds, `--config /dev/zero`
//! reads until memory runs out (7 GB in 15 s), and a 100,000-deep nested list keeps the YAML
//! parser busy for many seconds (its cost grows with the square of the depth) before its own
//! recursion limit refuses it. Both are refused here at once, with the file and the reason.

use std::io::Read;
use std::path::Path;

/// The largest config or params file read [bytes]: hundreds of times a real one, small
/// enough that reading and parsing it is instant.
pub const MAX_FILE_BYTES: u64 = 1024 * 1024;

/// The deepest nesting of mappings and sequences accepted: a config uses three levels
/// (`node: remap: {from: to}`), a params file four.
pub const MAX_NESTING: usize = 32;

/// Why a YAML input was refused before parsing.
#[derive(Debug, thiserror::Error)]
pub enum YamlInputError {
    /// The file could not be opened or read (the I/O error is the source, printed after).
    #[error("cannot read")]
    Read(#[from] std::io::Error),
    /// Larger than [`MAX_FILE_BYTES`] (or endless, like `/dev/zero`).
    #[error("larger than {limit_bytes} bytes (a config file is a few kB): refused")]
    TooLarge {
        /// The limit [bytes].
        limit_bytes: u64,
    },
    /// Not UTF-8 text.
    #[error("not UTF-8 text (at byte {valid_up_to})")]
    NotText {
        /// Bytes before the first invalid one.
        valid_up_to: usize,
    },
    /// Nested deeper than [`MAX_NESTING`].
    #[error("nested more than {limit} levels deep (at line {line}): refused")]
    TooDeep {
        /// The limit [levels].
        limit: usize,
        /// 1-based line where the limit was passed.
        line: usize,
    },
}

/// Reads `path` as text, refusing more than [`MAX_FILE_BYTES`] and more than [`MAX_NESTING`]
/// levels of nesting. Reads at most one byte past the limit, whatever the file is.
pub fn read_yaml_file(path: &Path) -> Result<String, YamlInputError> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(YamlInputError::TooLarge {
            limit_bytes: MAX_FILE_BYTES,
        });
    }
    let text = String::from_utf8(bytes).map_err(|e| YamlInputError::NotText {
        valid_up_to: e.utf8_error().valid_up_to(),
    })?;
    check_nesting(&text, MAX_NESTING)?;
    Ok(text)
}

/// Refuses `text` if its nesting may exceed `limit` levels, in one linear pass.
///
/// The depth is over-estimated, never under-estimated: block levels are the distinct
/// indentation widths open at a line, plus one per `- ` or `key:` that opens a nested block on
/// the same line, plus the open flow brackets (`[`, `{`) outside quotes and comments.
pub fn check_nesting(text: &str, limit: usize) -> Result<(), YamlInputError> {
    let mut indents: Vec<usize> = Vec::new();
    let mut flow_depth = 0usize;
    for (index, line) in text.lines().enumerate() {
        let content = line.trim_start_matches(' ');
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let indent = line.len() - content.len();
        if flow_depth == 0 {
            while indents.last().is_some_and(|&open| open > indent) {
                indents.pop();
            }
            if indents.last() != Some(&indent) {
                indents.push(indent);
            }
        }
        let mut inline_blocks = 0usize;
        let mut rest = content;
        while let Some(after) = rest.strip_prefix("- ").or_else(|| rest.strip_prefix("-\t")) {
            inline_blocks += 1;
            rest = after.trim_start();
        }
        let mut quote: Option<char> = None;
        let mut escaped = false;
        let mut previous = ' ';
        let mut deepest_flow = flow_depth;
        for c in rest.chars() {
            match quote {
                Some('"') if escaped => escaped = false,
                Some('"') if c == '\\' => escaped = true,
                Some(q) if c == q => quote = None,
                Some(_) => {}
                None => match c {
                    '#' if previous == ' ' || previous == '\t' => break,
                    // A quote opens a string only where a scalar starts (`it's` is plain text).
                    '"' | '\'' if matches!(previous, ' ' | '\t' | '[' | '{' | ',' | ':') => {
                        quote = Some(c)
                    }
                    '[' | '{' => {
                        flow_depth += 1;
                        deepest_flow = deepest_flow.max(flow_depth);
                    }
                    ']' | '}' => flow_depth = flow_depth.saturating_sub(1),
                    _ => {}
                },
            }
            previous = c;
        }
        if indents.len() + inline_blocks + deepest_flow > limit {
            return Err(YamlInputError::TooDeep {
                limit,
                line: index + 1,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_config_is_well_within_the_bounds() {
        let text = crate::config::DEFAULT_CONFIG_YAML;
        assert!((text.len() as u64) < MAX_FILE_BYTES / 100);
        check_nesting(text, 6).expect("default.yaml nests at most 6 levels");
    }

    #[test]
    fn deep_flow_lists_are_refused_at_once() {
        let text = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        let err = check_nesting(&text, MAX_NESTING).unwrap_err();
        assert!(
            matches!(err, YamlInputError::TooDeep { line: 1, .. }),
            "{err}"
        );
    }

    #[test]
    fn deep_block_nesting_is_refused_by_indentation_and_dashes() {
        let indented: String = (0..40)
            .map(|level| format!("{}k{level}:\n", " ".repeat(level)))
            .collect();
        assert!(matches!(
            check_nesting(&indented, MAX_NESTING),
            Err(YamlInputError::TooDeep { .. })
        ));
        let dashes = format!("{}x\n", "- ".repeat(40));
        assert!(matches!(
            check_nesting(&dashes, MAX_NESTING),
            Err(YamlInputError::TooDeep { line: 1, .. })
        ));
    }

    #[test]
    fn brackets_in_strings_and_comments_do_not_count() {
        let text = format!(
            "a: \"{}\"\nb: '{}'\nc: 1 # {}\n",
            "[".repeat(100),
            "{".repeat(100),
            "[".repeat(100)
        );
        check_nesting(&text, 4).unwrap();
    }

    #[test]
    fn quotes_inside_plain_text_or_escaped_do_not_hide_brackets() {
        let deep = "[".repeat(40);
        for text in [
            format!("x: [a'b, {deep}\n"),
            // `"a\\"` is a complete string (an escaped backslash), so the brackets count.
            format!("x: [\"a\\\\\", {deep}\n"),
        ] {
            assert!(
                matches!(
                    check_nesting(&text, MAX_NESTING),
                    Err(YamlInputError::TooDeep { .. })
                ),
                "{text}"
            );
        }
    }

    #[test]
    fn an_endless_file_is_refused_after_reading_one_byte_past_the_limit() {
        let err = read_yaml_file(Path::new("/dev/zero")).unwrap_err();
        assert!(matches!(err, YamlInputError::TooLarge { .. }), "{err}");
    }

    #[test]
    fn a_file_just_under_the_limit_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.yaml");
        let line = "# padding padding padding padding padding padding padding padding\n";
        let text = line.repeat((MAX_FILE_BYTES as usize - 20) / line.len());
        std::fs::write(&path, &text).unwrap();
        assert_eq!(read_yaml_file(&path).unwrap().len(), text.len());
    }
}
