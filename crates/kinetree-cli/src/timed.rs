//! Timed JSON lines: `{"t", "tau"}` of a torque schedule, `{"t", "q"}` of a
//! motion (which `simulate`'s own output is).

use std::io::BufRead;

use anyhow::{anyhow, Context};
use serde_json::Value;

/// A timed line: `{"t", "tau"}` of a torque schedule, `{"t", "q"}` of a motion.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedLine {
    /// Seconds.
    pub t: f64,
    pub tau: Option<Value>,
    pub q: Option<Value>,
    /// What `simulate` writes beside `t` and `q`, so that its output is a
    /// motion: known, and said to be unread.
    v: Option<Value>,
    kinetic_energy: Option<Value>,
    potential_energy: Option<Value>,
    energy: Option<Value>,
    /// `simulate`'s contacts of the step (the viewer draws them).
    pub contacts: Option<Value>,
}

impl TimedLine {
    /// The fields of a `simulate` line that a motion does not use (those in
    /// `used` aside).
    fn unread(&self, used: &[&str]) -> Vec<&'static str> {
        [
            ("v", self.v.is_some()),
            ("kinetic_energy", self.kinetic_energy.is_some()),
            ("potential_energy", self.potential_energy.is_some()),
            ("energy", self.energy.is_some()),
            ("contacts", self.contacts.is_some()),
        ]
        .into_iter()
        .filter_map(|(name, present)| (present && !used.contains(&name)).then_some(name))
        .collect()
    }
}

/// Reads timed JSON lines (`-` for stdin), calling `each(line)`; `field` is
/// the one value field a line of this file has. Errors name the file and
/// the line.
pub fn read_timed_lines(
    path: &str,
    what: &str,
    field: &str,
    each: impl FnMut(&TimedLine) -> Result<(), String>,
) -> anyhow::Result<()> {
    read_timed_lines_using(path, what, field, &[], each)
}

/// [`read_timed_lines`] for a reader that also uses the fields in `used`
/// (not warned about as unread).
pub fn read_timed_lines_using(
    path: &str,
    what: &str,
    field: &str,
    used: &[&str],
    mut each: impl FnMut(&TimedLine) -> Result<(), String>,
) -> anyhow::Result<()> {
    let reader: Box<dyn BufRead> = if path == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        Box::new(std::io::BufReader::new(
            std::fs::File::open(path).with_context(|| format!("{path}: cannot open the {what}"))?,
        ))
    };
    let mut warned = false;
    for (n, line) in reader.lines().enumerate() {
        let line = line.with_context(|| format!("{path}: line {}: cannot read", n + 1))?;
        if line.trim().is_empty() {
            continue;
        }
        let at = |e: String| anyhow!("{path}: line {}: {e}", n + 1);
        let timed: TimedLine =
            kinetree_formats::input::from_str(&line).map_err(|e| at(e.to_string()))?;
        let unread = timed.unread(used);
        if !unread.is_empty() && !warned {
            warned = true;
            eprintln!(
                "warning: {path}: line {}: {} not read: the {what} uses \"t\" and \"{field}\" only",
                n + 1,
                unread.join(", ")
            );
        }
        let other = if field == "q" { "tau" } else { "q" };
        let stray = if field == "q" { &timed.tau } else { &timed.q };
        if stray.is_some() {
            return Err(at(format!(
                "a {what} line has \"t\" and \"{field}\", not \"{other}\""
            )));
        }
        if !timed.t.is_finite() {
            return Err(at("expected a finite number \"t\" (s)".into()));
        }
        each(&timed).map_err(at)?;
    }
    Ok(())
}
