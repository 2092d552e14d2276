//! A drawing in pixel coordinates (y down), written either as PNG (through
//! the canvas) or as SVG text, so both formats show the same picture.

use std::fmt::Write;

use super::canvas::{Canvas, Rgb};

#[derive(Clone, Debug)]
pub enum Item {
    Line {
        a: (f64, f64),
        b: (f64, f64),
        width: f64,
        color: Rgb,
    },
    Disc {
        center: (f64, f64),
        radius: f64,
        color: Rgb,
    },
    /// Text with its top-left corner at `at`, glyphs `size` pixels tall.
    Text {
        at: (f64, f64),
        text: String,
        size: f64,
        color: Rgb,
    },
}

#[derive(Clone, Debug)]
pub struct Drawing {
    pub width: u32,
    pub height: u32,
    pub background: Rgb,
    pub items: Vec<Item>,
}

impl Drawing {
    pub fn new(width: u32, height: u32, background: Rgb) -> Drawing {
        Drawing {
            width,
            height,
            background,
            items: Vec::new(),
        }
    }

    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, color: Rgb) {
        self.items.push(Item::Line { a, b, width, color });
    }

    pub fn disc(&mut self, center: (f64, f64), radius: f64, color: Rgb) {
        self.items.push(Item::Disc {
            center,
            radius,
            color,
        });
    }

    pub fn text(&mut self, at: (f64, f64), text: &str, size: f64, color: Rgb) {
        self.items.push(Item::Text {
            at,
            text: text.to_string(),
            size,
            color,
        });
    }

    /// Pixel width of `text` at `size` (the 5×7 font: 6 columns a glyph).
    pub fn text_width(text: &str, size: f64) -> f64 {
        let scale = (size / 7.0).round().max(1.0);
        text.chars().count() as f64 * 6.0 * scale
    }

    pub fn canvas(&self) -> Canvas {
        let mut c = Canvas::new(self.width, self.height, self.background);
        for item in &self.items {
            match item {
                Item::Line { a, b, width, color } => {
                    c.line(*a, *b, width.round().max(1.0) as i64, *color)
                }
                Item::Disc {
                    center,
                    radius,
                    color,
                } => c.disc(*center, *radius, *color),
                Item::Text {
                    at,
                    text,
                    size,
                    color,
                } => {
                    let scale = (size / 7.0).round().max(1.0) as i64;
                    c.text(
                        at.0.round() as i64,
                        at.1.round() as i64,
                        text,
                        scale,
                        *color,
                    )
                }
            }
        }
        c
    }

    pub fn png(&self) -> Vec<u8> {
        self.canvas().png()
    }

    /// The drawing as SVG text.
    pub fn svg(&self) -> Result<String, std::fmt::Error> {
        let mut s = String::new();
        self.write_svg(&mut s)?;
        Ok(s)
    }

    fn write_svg(&self, s: &mut String) -> std::fmt::Result {
        let hex = |c: &Rgb| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
        writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
            w = self.width,
            h = self.height
        )?;
        writeln!(
            s,
            r#"<rect width="100%" height="100%" fill="{}"/>"#,
            hex(&self.background)
        )?;
        for item in &self.items {
            match item {
                Item::Line { a, b, width, color } => writeln!(
                    s,
                    r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{}" stroke-width="{:.1}" stroke-linecap="round"/>"#,
                    a.0,
                    a.1,
                    b.0,
                    b.1,
                    hex(color),
                    width
                ),
                Item::Disc {
                    center,
                    radius,
                    color,
                } => writeln!(
                    s,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="{}"/>"#,
                    center.0,
                    center.1,
                    radius,
                    hex(color)
                ),
                Item::Text {
                    at,
                    text,
                    size,
                    color,
                } => writeln!(
                    s,
                    r#"<text x="{:.2}" y="{:.2}" font-family="monospace" font-size="{:.1}" fill="{}">{}</text>"#,
                    at.0,
                    at.1 + size,
                    size * 1.2,
                    hex(color),
                    escape(text)
                ),
            }?;
        }
        s.push_str("</svg>\n");
        Ok(())
    }

    /// PNG or SVG by the path's extension.
    pub fn write(&self, path: &str) -> anyhow::Result<()> {
        use anyhow::Context;
        let bytes = if path.ends_with(".svg") {
            self.svg()?.into_bytes()
        } else if path.ends_with(".png") {
            self.png()
        } else {
            anyhow::bail!("{path}: the picture must be a .png or .svg file");
        };
        std::fs::write(path, bytes).with_context(|| format!("{path}: cannot write"))
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
