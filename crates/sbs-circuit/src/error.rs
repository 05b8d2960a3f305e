//! Errors with a source location (file, line, column), for netlists and event files.

use std::fmt;

/// A problem in a user's input file, located at a line and column.
///
/// `Display` prints `file:line:column: message`, the form compilers use, so
/// editors can jump to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceError {
    /// The file name as given by the user (or `<builtin NAME>`).
    pub file: String,
    /// 1-based line of the offending text.
    pub line: usize,
    /// 1-based column (in characters) of the offending text.
    pub column: usize,
    /// What is wrong, naming the element and key and what was expected.
    pub message: String,
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: {}", self.file, self.line, self.column, self.message)
    }
}

impl std::error::Error for SourceError {}

/// Convert a byte offset in `src` into a 1-based (line, column) pair.
/// Offsets past the end point at the end; columns count characters.
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(src.len());
    // Step back to a char boundary so slicing cannot panic.
    let mut o = offset;
    while o > 0 && !src.is_char_boundary(o) {
        o -= 1;
    }
    let before = &src[..o];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Builds [`SourceError`]s for one input file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Locator<'a> {
    pub src: &'a str,
    pub file: &'a str,
}

impl Locator<'_> {
    /// An error at byte `offset`.
    pub fn at(&self, offset: usize, message: impl Into<String>) -> SourceError {
        let (line, column) = line_col(self.src, offset);
        SourceError {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    /// Convert a TOML syntax/shape error (which carries a span) into a
    /// located error. The toml crate's message is multi-line with a source
    /// excerpt; keep only its first line, the location is ours.
    pub fn toml_error(&self, e: &toml::de::Error) -> SourceError {
        let offset = e.span().map_or(0, |s| s.start);
        let msg = e.message().lines().next().unwrap_or("invalid TOML").trim();
        self.at(offset, msg.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_lines_and_characters() {
        let src = "a = 1\nbé = 2\n";
        assert_eq!(line_col(src, 0), (1, 1));
        assert_eq!(line_col(src, 6), (2, 1));
        // 'é' is two bytes: the '=' after "bé " is the 4th character.
        let eq = src[6..].find('=').unwrap() + 6;
        assert_eq!(line_col(src, eq), (2, 4));
        assert_eq!(line_col(src, 10_000), (3, 1));
    }

    #[test]
    fn line_col_inside_multibyte_char_does_not_panic() {
        let src = "é";
        assert_eq!(line_col(src, 1), (1, 1));
    }
}
