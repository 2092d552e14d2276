//! Inputs one at a time (`--q`) or a JSON-lines batch (`--batch`): each line
//! answered in order, and flushed as soon as it is answered; a bad line is answered with an error and reported on
//! stderr with its line number, and the run ends with a non-zero code.

use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;

use anyhow::Context;
use clap::ArgMatches;
use serde_json::{json, Value};

/// Calls `answer` on each input object and prints what it returns.
/// With `--q`, the input is `{"q": …}` and the answer is printed pretty.
pub fn for_each_input(
    m: &ArgMatches,
    mut answer: impl FnMut(&Value) -> Result<Value, String>,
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
                        Err("expected a JSON object with \"q\"".to_string())
                    }
                });
            let id = input
                .as_ref()
                .ok()
                .and_then(|v| v.get("id").cloned())
                .unwrap_or(Value::Null);
            let result = input.and_then(|v| answer(&v));
            let mut reply = match result {
                Ok(r) => r,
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
        out.flush()?;
        return Ok(if failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        });
    }
    let q: Value = match m.get_one::<String>("q") {
        Some(text) => {
            serde_json::from_str(text).map_err(|e| anyhow::anyhow!("--q: not JSON: {e}"))?
        }
        None => json!({}),
    };
    let reply = answer(&json!({ "q": q })).map_err(|e| anyhow::anyhow!("--q: {e}"))?;
    let mut text = String::new();
    write_readable(&reply, 0, &mut text);
    out.write_all(text.as_bytes())?;
    out.write_all(b"\n")?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// The `"q"` field of an input line (an empty object when absent).
pub fn q_field(input: &Value) -> &Value {
    static EMPTY: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
    input
        .get("q")
        .unwrap_or_else(|| EMPTY.get_or_init(|| json!({})))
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
