//! Reading BVH text: lenient where real files are sloppy (any line endings,
//! tabs, names with spaces, no final newline, rows after the declared
//! frames), strict where data would be lost (too few rows, short rows,
//! unknown channels, non-numbers).

use kinetree::animation::euler::Axis;
use kinetree::math::{Real, Vec3};

use super::{Bvh, BvhJoint, Channel};
use crate::diagnostics::{ParseError, Position, Warning};

/// A BVH file read, with what it held that was not used.
#[derive(Clone, Debug)]
pub struct LoadedBvh {
    /// The file in its own numbers.
    pub bvh: Bvh,
    /// What was repaired or not read, with where.
    pub warnings: Vec<Warning>,
}

/// Lines split at CR, LF or CRLF, numbered from 1.
struct Lines<'a> {
    rest: &'a str,
    number: u32,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            rest: text,
            number: 0,
        }
    }
    /// The next line and its number, or `None` at the end.
    fn next_line(&mut self) -> Option<(u32, &'a str)> {
        if self.rest.is_empty() {
            return None;
        }
        self.number += 1;
        let bytes = self.rest.as_bytes();
        let end = bytes
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(bytes.len());
        let line = &self.rest[..end];
        let skip = match (bytes.get(end), bytes.get(end + 1)) {
            (Some(b'\r'), Some(b'\n')) => 2,
            (Some(_), _) => 1,
            (None, _) => 0,
        };
        self.rest = &self.rest[end + skip..];
        Some((self.number, line))
    }
    /// The next line that is not blank.
    fn next_content(&mut self) -> Option<(u32, &'a str)> {
        loop {
            let (n, l) = self.next_line()?;
            if !l.trim().is_empty() {
                return Some((n, l));
            }
        }
    }
}

fn at(line: u32) -> Option<Position> {
    Some(Position { line, column: 1 })
}

fn err(line: u32, msg: impl Into<String>) -> ParseError {
    ParseError::new(at(line), msg)
}

fn number(token: &str, line: u32, what: &str) -> Result<Real, ParseError> {
    match token.parse::<Real>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(err(
            line,
            format!("{what}: `{token}` is not a finite number"),
        )),
        Err(_) => Err(err(
            line,
            format!("{what}: expected a number, found `{token}`"),
        )),
    }
}

fn channel(token: &str) -> Option<Channel> {
    let t = token.to_ascii_lowercase();
    let axis = match t.as_bytes().first()? {
        b'x' => Axis::X,
        b'y' => Axis::Y,
        b'z' => Axis::Z,
        _ => return None,
    };
    match &t[1..] {
        "position" => Some(Channel::Position(axis)),
        "rotation" => Some(Channel::Rotation(axis)),
        _ => None,
    }
}

/// Reads a BVH document.
pub fn parse_bvh(text: &str) -> Result<LoadedBvh, ParseError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(ParseError::new(at(1), "empty file: expected `HIERARCHY`"));
    }
    if let Some(i) = text
        .bytes()
        .position(|b| b == 0 || (b < 0x20 && !b"\t\n\r\x0b\x0c".contains(&b)))
    {
        let line = 1 + text.as_bytes()[..i].iter().filter(|&&b| b == b'\n').count() as u32;
        return Err(err(
            line,
            "binary data (a control byte) where BVH text was expected",
        ));
    }
    let mut lines = Lines::new(text);
    let mut warnings = Vec::new();
    let Some((n, first)) = lines.next_content() else {
        return Err(err(1, "empty file: expected `HIERARCHY`"));
    };
    if first.trim() != "HIERARCHY" {
        return Err(err(
            n,
            format!("expected `HIERARCHY`, found `{}`", first.trim()),
        ));
    }
    let mut joints: Vec<BvhJoint> = Vec::new();
    // The open blocks: a joint's index, or `None` for an End Site.
    let mut stack: Vec<Option<usize>> = Vec::new();
    // What the last line opened, waiting for its `{`.
    let mut pending: Option<Option<usize>> = None;
    let mut channel_count = 0usize;
    let motion_line = loop {
        let Some((n, raw)) = lines.next_content() else {
            let line = lines.number.max(1);
            return Err(if stack.is_empty() && !joints.is_empty() {
                err(line, "missing `MOTION` section after the hierarchy")
            } else {
                err(
                    line,
                    "the hierarchy ends before its blocks are closed (unbalanced braces)",
                )
            });
        };
        let mut line = raw.trim();
        // `ROOT Hips {` on one line: the brace opens the block.
        let mut opens = false;
        if line.len() > 1 && line.ends_with('{') {
            line = line[..line.len() - 1].trim_end();
            opens = true;
        }
        let (keyword, rest) = match line.find(|c: char| c.is_whitespace()) {
            Some(i) => (&line[..i], line[i..].trim()),
            None => (line, ""),
        };
        match keyword {
            "{" => {
                let Some(block) = pending.take() else {
                    return Err(err(n, "`{` without a ROOT, JOINT or End Site before it"));
                };
                stack.push(block);
            }
            "}" => {
                if pending.is_some() {
                    return Err(err(n, "`}` where `{` was expected"));
                }
                if stack.pop().is_none() {
                    return Err(err(n, "`}` closes nothing (unbalanced braces)"));
                }
            }
            "ROOT" | "JOINT" => {
                if pending.is_some() {
                    return Err(err(n, format!("`{keyword}` where `{{` was expected")));
                }
                if keyword == "ROOT" && !stack.is_empty() {
                    return Err(err(n, "ROOT inside another joint's block"));
                }
                if keyword == "JOINT" && stack.is_empty() {
                    return Err(err(n, "JOINT outside any ROOT's block"));
                }
                let parent = match stack.last() {
                    Some(Some(p)) => Some(*p),
                    Some(None) => return Err(err(n, "a joint inside an End Site")),
                    None => None,
                };
                if rest.is_empty() {
                    return Err(err(n, format!("{keyword} without a name")));
                }
                joints.push(BvhJoint {
                    name: rest.to_string(),
                    parent,
                    offset: Vec3::ZERO,
                    channels: Vec::new(),
                    channel_start: channel_count,
                    end_site: None,
                    line: n,
                });
                pending = Some(Some(joints.len() - 1));
            }
            "End" if rest.split_whitespace().next() == Some("Site") => {
                match stack.last() {
                    Some(Some(j)) => {
                        if joints[*j].end_site.is_some() {
                            warnings.push(Warning {
                                position: at(n),
                                message: format!(
                                    "joint `{}` has a second End Site; the last one is kept",
                                    joints[*j].name
                                ),
                            });
                        }
                        joints[*j].end_site = Some(Vec3::ZERO);
                    }
                    _ => return Err(err(n, "End Site outside a joint's block")),
                }
                pending = Some(None);
            }
            "OFFSET" => {
                let v: Vec<&str> = rest.split_whitespace().collect();
                if v.len() != 3 {
                    return Err(err(n, format!("OFFSET needs 3 numbers, found {}", v.len())));
                }
                let o = Vec3([
                    number(v[0], n, "OFFSET")?,
                    number(v[1], n, "OFFSET")?,
                    number(v[2], n, "OFFSET")?,
                ]);
                match stack.last() {
                    Some(Some(j)) => joints[*j].offset = o,
                    Some(None) => {
                        if let Some(Some(j)) = stack.iter().rev().nth(1) {
                            joints[*j].end_site = Some(o);
                        }
                    }
                    None => return Err(err(n, "OFFSET outside a block")),
                }
            }
            "CHANNELS" => {
                let Some(Some(j)) = stack.last().copied() else {
                    return Err(err(n, "CHANNELS outside a joint's block"));
                };
                let mut tokens = rest.split_whitespace();
                let count = tokens.next().unwrap_or("");
                let count: usize = count.parse().map_err(|_| {
                    err(n, format!("CHANNELS: expected a channel count, found `{count}`"))
                })?;
                let names: Vec<&str> = tokens.collect();
                if names.len() != count {
                    return Err(err(
                        n,
                        format!("CHANNELS declares {count} channels but names {}", names.len()),
                    ));
                }
                let mut channels = Vec::with_capacity(count);
                for name in names {
                    channels.push(channel(name).ok_or_else(|| {
                        err(n, format!("unknown channel `{name}`: expected Xposition … Zrotation"))
                    })?);
                }
                if !joints[j].channels.is_empty() {
                    return Err(err(n, format!("joint `{}` has two CHANNELS lines", joints[j].name)));
                }
                // Channels count in file order: this joint's start is now.
                joints[j].channel_start = channel_count;
                channel_count += channels.len();
                joints[j].channels = channels;
            }
            "MOTION" => {
                if !stack.is_empty() || pending.is_some() {
                    return Err(err(n, "MOTION before the hierarchy's blocks are closed (unbalanced braces)"));
                }
                break n;
            }
            other => {
                return Err(err(n, format!(
                    "unexpected `{other}` in the hierarchy: expected ROOT, JOINT, End Site, OFFSET, CHANNELS, braces or MOTION"
                )))
            }
        }
        if opens {
            let Some(block) = pending.take() else {
                return Err(err(n, "`{` without a ROOT, JOINT or End Site before it"));
            };
            stack.push(block);
        }
    };
    if joints.is_empty() {
        return Err(err(motion_line, "the hierarchy has no ROOT"));
    }
    // Channel starts must follow file order, which is also joint order.
    let (frame_count, frame_time) = read_motion_header(&mut lines, motion_line)?;
    // Every value takes at least two bytes of text: reserve no more than that.
    let mut motion = Vec::with_capacity(
        frame_count
            .saturating_mul(channel_count)
            .min(text.len() / 2),
    );
    let mut rows = 0usize;
    while rows < frame_count {
        let Some((n, line)) = lines.next_content() else {
            return Err(err(
                lines.number.max(motion_line),
                format!("the file ends after {rows} of the {frame_count} frames it declares"),
            ));
        };
        let before = motion.len();
        for token in line.split_ascii_whitespace() {
            match token.parse::<Real>() {
                Ok(x) if x.is_finite() => motion.push(x),
                _ => {
                    return Err(number(token, n, &format!("frame {rows}"))
                        .err()
                        .unwrap_or_else(|| err(n, "bad value")))
                }
            }
        }
        let got = motion.len() - before;
        if got != channel_count {
            return Err(err(
                n,
                format!(
                    "frame {rows} has {got} values; the hierarchy has {channel_count} channels"
                ),
            ));
        }
        rows += 1;
    }
    let mut extra = 0usize;
    let mut first_extra = 0;
    while let Some((n, _)) = lines.next_content() {
        if extra == 0 {
            first_extra = n;
        }
        extra += 1;
    }
    if extra > 0 {
        warnings.push(Warning {
            position: at(first_extra),
            message: format!(
                "{extra} rows after the {frame_count} declared frames are not frames and were not read"
            ),
        });
    }
    let mut names = std::collections::HashSet::new();
    for j in &mut joints {
        if !names.insert(j.name.clone()) {
            let mut k = 2;
            while names.contains(&format!("{} ({k})", j.name)) {
                k += 1;
            }
            let renamed = format!("{} ({k})", j.name);
            warnings.push(Warning {
                position: at(j.line),
                message: format!("a second joint named `{}` is called `{renamed}`", j.name),
            });
            names.insert(renamed.clone());
            j.name = renamed;
        }
    }
    let frame_time = if frame_time == 0.0 {
        warnings.push(Warning {
            position: at(motion_line),
            message: "Frame Time is 0; 1/30 s is used".into(),
        });
        1.0 / 30.0
    } else {
        frame_time
    };
    Ok(LoadedBvh {
        bvh: Bvh {
            joints,
            channel_count,
            frame_time,
            frame_count,
            motion,
        },
        warnings,
    })
}

/// `Frames: N` and `Frame Time: T` after `MOTION`.
fn read_motion_header(lines: &mut Lines, motion_line: u32) -> Result<(usize, Real), ParseError> {
    let Some((n, line)) = lines.next_content() else {
        return Err(err(motion_line, "MOTION without `Frames:`"));
    };
    let count = line
        .trim()
        .strip_prefix("Frames:")
        .ok_or_else(|| err(n, format!("expected `Frames: N`, found `{}`", line.trim())))?
        .trim();
    let frame_count: usize = match count.parse::<i64>() {
        Ok(c) if c < 0 => return Err(err(n, format!("negative frame count {c}"))),
        Ok(c) => usize::try_from(c).map_err(|_| err(n, "frame count too large"))?,
        Err(_) => {
            return Err(err(
                n,
                format!("Frames: expected a whole number, found `{count}`"),
            ))
        }
    };
    let Some((n, line)) = lines.next_content() else {
        return Err(err(n, "missing `Frame Time:`"));
    };
    let t = line
        .trim()
        .strip_prefix("Frame Time:")
        .ok_or_else(|| {
            err(
                n,
                format!("expected `Frame Time: T`, found `{}`", line.trim()),
            )
        })?
        .trim();
    let frame_time = number(t, n, "Frame Time")?;
    if frame_time < 0.0 {
        return Err(err(n, format!("negative Frame Time {frame_time}")));
    }
    Ok((frame_count, frame_time))
}
