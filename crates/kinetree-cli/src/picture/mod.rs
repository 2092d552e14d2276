//! Pictures: a pixel canvas, PNG and SVG files, skeleton drawings through
//! cameras, all written by kinetree itself.

pub mod canvas;
pub mod drawing;
pub mod png;
pub mod skeleton;
