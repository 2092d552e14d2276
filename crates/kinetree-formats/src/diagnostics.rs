//! Errors and warnings shared by the format readers: each names the line
//! (and column) of the input it is about.

use std::fmt;

/// A place in a text input, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Position {
    /// Line, from 1.
    pub line: u32,
    /// Column, from 1.
    pub column: u32,
}

/// Why an input could not be read.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    /// Where, when known.
    pub position: Option<Position>,
    /// What is wrong.
    pub message: String,
}

impl ParseError {
    /// An error at `position`.
    pub fn new(position: Option<Position>, message: impl Into<String>) -> ParseError {
        ParseError {
            position,
            message: message.into(),
        }
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some(p) => write!(f, "line {}, column {}: {}", p.line, p.column, self.message),
            None => f.write_str(&self.message),
        }
    }
}

impl std::error::Error for ParseError {}

/// Content that was read but not fully used: never dropped silently.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    /// Where, when known.
    pub position: Option<Position>,
    /// What was dropped, repaired or not read.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.position {
            Some(p) => write!(f, "line {}: {}", p.line, self.message),
            None => f.write_str(&self.message),
        }
    }
}
