//! Errors as one line of text, for the edges inside the library that need a `String` (a
//! reason field, a log line): the error's message and then each of its sources, each once,
//! joined by `": "`, as anyhow's `{:#}` prints a chain. The library's errors follow one rule
//! for this to work: a variant that wraps a cause says its own part in its Display and leaves
//! the cause to `source()`, never both.

use std::error::Error;

/// `err` and its sources, joined by `": "`.
pub fn one_line(err: &(dyn Error + 'static)) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_appears_once_after_the_context() {
        let err = crate::config::yaml_input::YamlInputError::Read(std::io::Error::from(
            std::io::ErrorKind::NotFound,
        ));
        assert_eq!(one_line(&err), "cannot read: entity not found");
    }
}
