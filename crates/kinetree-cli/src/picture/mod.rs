//! Pictures: a pixel canvas, PNG and SVG files, skeleton drawings through
//! cameras, lit meshes through a software rasterizer, all written by
//! kinetree itself.

pub mod canvas;
pub mod drawing;
pub mod lit;
pub mod png;
pub mod raster;
pub mod skeleton;
