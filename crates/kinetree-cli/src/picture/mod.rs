//! Pictures: a pixel canvas and PNG files, written by kinetree itself.

pub mod canvas;
pub mod png;
