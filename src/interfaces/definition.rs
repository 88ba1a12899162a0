//! A small parser for the ROS 2 interface definition language (`.msg` / `.srv`), enough to list
//! the fields of the files in `msg/` so tests can hold the Rust structs to them.
//!
//! Supported: comments (`#` to end of line), blank lines, `TYPE NAME`, `TYPE NAME DEFAULT`,
//! constants (`TYPE NAME=VALUE`, skipped: they are not fields), and the `---` separator of
//! `.srv` files. Arrays and bounded strings are accepted as type text but not interpreted.

/// One field of a message definition, as written in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldDef {
    /// The type as written, e.g. `float64`, `std_msgs/Header`.
    pub type_name: String,
    /// The field name, lower snake_case.
    pub name: String,
}

/// Why a definition text could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DefinitionError {
    /// A non-comment line that is not `TYPE NAME [DEFAULT]` or a constant. Not recoverable: the
    /// file is malformed.
    #[error("line {line}: expected `TYPE NAME`, got `{text}`")]
    MalformedLine {
        /// 1-based line number.
        line: usize,
        /// The offending line, comment stripped.
        text: String,
    },
    /// A field name that ROS 2 would reject (must match `[a-z][a-z0-9_]*`, no `__`, no trailing `_`).
    #[error("line {line}: field name `{name}` is not lower snake_case as ROS 2 requires")]
    BadFieldName {
        /// 1-based line number.
        line: usize,
        /// The rejected name.
        name: String,
    },
    /// A `.srv` text without exactly one `---` line.
    #[error("a service definition needs exactly one `---` line, found {found}")]
    ServiceSeparator {
        /// How many separator lines were found.
        found: usize,
    },
}

/// Lists the fields of a message definition in file order.
pub fn parse_fields(text: &str) -> Result<Vec<FieldDef>, DefinitionError> {
    let mut fields = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let code = raw.split('#').next().unwrap_or("").trim();
        if code.is_empty() {
            continue;
        }
        let mut words = code.split_whitespace();
        let (Some(type_name), Some(rest)) = (words.next(), words.next()) else {
            return Err(DefinitionError::MalformedLine {
                line,
                text: code.to_string(),
            });
        };
        if code.contains('=') {
            // A constant (`int32 FOO=1`): part of the type, not a field.
            continue;
        }
        if !is_valid_field_name(rest) {
            return Err(DefinitionError::BadFieldName {
                line,
                name: rest.to_string(),
            });
        }
        fields.push(FieldDef {
            type_name: type_name.to_string(),
            name: rest.to_string(),
        });
    }
    Ok(fields)
}

/// Splits a `.srv` text into its request and response parts (the `---` line excluded).
pub fn split_service(text: &str) -> Result<(&str, &str), DefinitionError> {
    let mut separator = None;
    let mut found = 0;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        if line.trim() == "---" {
            found += 1;
            separator = Some((offset, offset + line.len()));
        }
        offset += line.len();
    }
    match (found, separator) {
        (1, Some((start, end))) => Ok((&text[..start], &text[end..])),
        _ => Err(DefinitionError::ServiceSeparator { found }),
    }
}

fn is_valid_field_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !name.contains("__")
        && !name.ends_with('_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_listed_in_order_without_comments_or_constants() {
        let text = "# a comment\nfloat64 pressure_mmhg # trailing\n\nint32 LIMIT=3\nstd_msgs/Header header\nuint8 mode 2\n";
        let fields = parse_fields(text).unwrap();
        let names: Vec<_> = fields
            .iter()
            .map(|f| (f.type_name.as_str(), f.name.as_str()))
            .collect();
        assert_eq!(
            names,
            [
                ("float64", "pressure_mmhg"),
                ("std_msgs/Header", "header"),
                ("uint8", "mode")
            ]
        );
    }

    #[test]
    fn a_line_without_a_name_is_rejected_with_its_number() {
        assert_eq!(
            parse_fields("float64 a\nfloat64\n"),
            Err(DefinitionError::MalformedLine {
                line: 2,
                text: "float64".into()
            })
        );
    }

    #[test]
    fn camel_case_field_names_are_rejected() {
        assert!(matches!(
            parse_fields("float64 rrInterval"),
            Err(DefinitionError::BadFieldName { line: 1, .. })
        ));
    }

    #[test]
    fn a_service_splits_at_its_separator() {
        let (request, response) = split_service("float64 a\n---\nbool success\n").unwrap();
        assert_eq!(request, "float64 a\n");
        assert_eq!(response, "bool success\n");
        assert_eq!(
            split_service("float64 a\n"),
            Err(DefinitionError::ServiceSeparator { found: 0 })
        );
    }
}
