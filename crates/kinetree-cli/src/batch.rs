//! Inputs one at a time (`--q`) or a JSON-lines batch (`--batch`): each line
//! read into a typed line (unknown fields are errors), answered in order,
//! and flushed as soon as it is answered; an answer's "warnings" (values
//! outside joint limits) are said on stderr too; a bad line is answered with an error and reported on
//! stderr with its line number, and the run ends with a non-zero code.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use anyhow::Context;
use clap::ArgMatches;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::{json, Value};

/// A batch line of `fk` and `jacobian`: `{"id", "q"}`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QLine {
    /// Echoed back, any JSON value.
    #[allow(dead_code)]
    pub id: Option<Value>,
    /// Joint values keyed by name (omitted joints neutral).
    pub q: Option<Value>,
}

impl QLine {
    /// The `q` object (an empty one when absent).
    pub fn q(&self) -> &Value {
        static EMPTY: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
        self.q
            .as_ref()
            .unwrap_or_else(|| EMPTY.get_or_init(|| json!({})))
    }
}

/// Calls `answer` on each input and prints what it returns. With `--batch`,
/// each line is read as an `L` (unknown fields are errors, as is anything
/// not an object); without, `single` is the one input, built from the
/// command's flags, and errors are prefixed with `single_flag` when given.
pub fn for_each_input<L: DeserializeOwned>(
    m: &ArgMatches,
    single: L,
    single_flag: Option<&str>,
    mut answer: impl FnMut(L) -> Result<Value, String>,
) -> anyhow::Result<ExitCode> {
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    if let Some(path) = m.get_one::<String>("batch") {
        let reader: Box<dyn BufRead> = if path == "-" {
            Box::new(std::io::stdin().lock())
        } else {
            let f = std::fs::File::open(path)
                .with_context(|| format!("{path}: cannot open the batch file"))?;
            Box::new(std::io::BufReader::new(f))
        };
        let mut failed = 0usize;
        for (n, line) in reader.lines().enumerate() {
            let line = line.with_context(|| format!("{path}: line {}: cannot read", n + 1))?;
            if line.trim().is_empty() {
                continue;
            }
            let input: Result<Value, String> = serde_json::from_str(&line)
                .map_err(|e| format!("not JSON: {e}"))
                .and_then(|v: Value| {
                    if v.is_object() {
                        Ok(v)
                    } else {
                        Err("expected a JSON object".to_string())
                    }
                });
            let id = input
                .as_ref()
                .ok()
                .and_then(|v| v.get("id").cloned())
                .unwrap_or(Value::Null);
            let result = input
                .and_then(|v| {
                    kinetree_formats::input::from_value::<L>(&v).map_err(|e| e.to_string())
                })
                .and_then(&mut answer);
            let mut reply = match result {
                Ok(r) => {
                    for w in warnings_of(&r) {
                        eprintln!("warning: {path}: line {}: {w}", n + 1);
                    }
                    r
                }
                Err(e) => {
                    failed += 1;
                    eprintln!("error: {path}: line {}: {e}", n + 1);
                    json!({ "error": e })
                }
            };
            let mut ordered = serde_json::Map::new();
            ordered.insert("id".into(), id);
            if let Value::Object(fields) = &mut reply {
                ordered.append(fields);
            }
            serde_json::to_writer(&mut out, &Value::Object(ordered))?;
            out.write_all(b"\n")?;
            // Each answer goes out as soon as it is known: a script can keep
            // one process as a co-process, sending a line and reading its answer.
            out.flush()?;
        }
        return Ok(if failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        });
    }
    let mut reply = answer(single).map_err(|e| match single_flag {
        Some(flag) => anyhow::anyhow!("{flag}: {e}"),
        None => anyhow::anyhow!("{e}"),
    })?;
    for w in warnings_of(&reply) {
        match single_flag {
            Some(flag) => eprintln!("warning: {flag}: {w}"),
            None => eprintln!("warning: {w}"),
        }
    }
    if let Value::Object(fields) = &mut reply {
        fields.remove(WARNINGS);
    }
    let mut text = String::new();
    write_readable(&reply, 0, &mut text);
    out.write_all(text.as_bytes())?;
    out.write_all(b"\n")?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// The field of an answer that holds its warnings (said on stderr too).
pub const WARNINGS: &str = "warnings";

fn warnings_of(reply: &Value) -> Vec<String> {
    reply[WARNINGS]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|w| w.as_str().map(str::to_string))
        .collect()
}

/// Adds "warnings" to an answer when `q` has joints outside their limits.
pub fn with_limit_warnings(mut reply: Value, model: &kinetree::Model, q: &[f64]) -> Value {
    let out = kinetree_formats::json::outside_limits(model, q);
    if !out.is_empty() {
        reply[WARNINGS] = json!(out);
    }
    reply
}

/// `--q` as a [`QLine`] (no `--q`: every joint neutral).
pub fn q_flag(m: &ArgMatches) -> anyhow::Result<QLine> {
    Ok(QLine {
        id: None,
        q: json_flag(m, "q")?,
    })
}

/// A JSON flag's value, if given; the error names the flag.
pub fn json_flag(m: &ArgMatches, name: &str) -> anyhow::Result<Option<Value>> {
    m.get_one::<String>(name)
        .map(|t| serde_json::from_str(t).map_err(|e| anyhow::anyhow!("--{name}: not JSON: {e}")))
        .transpose()
}

/// JSON laid out for people: objects one field a line, arrays of numbers (and
/// arrays of such arrays, like a rotation matrix) on one line.
pub fn write_readable(v: &Value, indent: usize, out: &mut String) {
    fn flat(v: &Value) -> bool {
        match v {
            Value::Array(items) => items.iter().all(|i| {
                !i.is_object()
                    && (!i.is_array()
                        || i.as_array()
                            .is_some_and(|a| a.iter().all(|x| !x.is_array() && !x.is_object())))
            }),
            Value::Object(_) => false,
            _ => true,
        }
    }
    match v {
        Value::Object(fields) if !fields.is_empty() => {
            out.push_str("{\n");
            for (k, (name, field)) in fields.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                out.push_str(&Value::String(name.clone()).to_string());
                out.push_str(": ");
                write_readable(field, indent + 1, out);
                if k + 1 < fields.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push_str(&"  ".repeat(indent));
            out.push('}');
        }
        Value::Array(items) if !flat(v) => {
            out.push_str("[\n");
            for (k, item) in items.iter().enumerate() {
                out.push_str(&"  ".repeat(indent + 1));
                write_readable(item, indent + 1, out);
                if k + 1 < items.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            out.push_str(&"  ".repeat(indent));
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// Writes `text` and a newline to stdout; a closed pipe comes back as an error.
pub fn print_out(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.write_all(b"\n")?;
    out.flush()
}

/// A buffered writer to `path`, or to stdout for `-`.
pub fn open_output(path: &str) -> anyhow::Result<std::io::BufWriter<Box<dyn std::io::Write>>> {
    use anyhow::Context;
    let sink: Box<dyn std::io::Write> = if path == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(std::fs::File::create(path).with_context(|| format!("{path}: cannot create"))?)
    };
    Ok(std::io::BufWriter::new(sink))
}

/// A start outside the joint limits is allowed (the limits push back) but said.
pub fn warn_outside_limits(model: &kinetree::Model, q0: &[f64], label: &str) {
    for out in kinetree_formats::json::outside_limits(model, q0) {
        eprintln!("warning: {label}: the start has {out}");
    }
}

/// A velocity-sized value keyed by joint name; zero when absent.
pub fn v_field(
    model: &kinetree::Model,
    value: Option<&Value>,
    key: &str,
) -> Result<Vec<f64>, String> {
    match value {
        None | Some(Value::Null) => Ok(vec![0.0; model.nv()]),
        Some(v) => kinetree_formats::json::v_from_json(model, key, v).map_err(|e| e.to_string()),
    }
}
