//! One `kinetree … --batch -` process driven line by line, as a script keeps
//! a co-process: each answer arrives before the next line is sent.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use serde_json::Value;

#[test]
fn batch_mode_answers_each_line_before_the_next_is_sent() {
    for args in [
        vec!["fk", "builtin:planar2", "--batch", "-"],
        vec!["dynamics", "builtin:planar2", "--batch", "-"],
        vec![
            "ik",
            "builtin:planar2",
            "--frame",
            "tip",
            "--position-only",
            "--batch",
            "-",
        ],
    ] {
        let mut child = Command::new(common::binary())
            .args(&args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut input = child.stdin.take().unwrap();
        let mut output = BufReader::new(child.stdout.take().unwrap());
        for k in 0..5 {
            let line = if args[0] == "ik" {
                format!(
                    "{{\"id\": {k}, \"target\": {{\"translation\": [{}, 0.5, 0]}}}}\n",
                    0.1 * k as f64
                )
            } else {
                format!(
                    "{{\"id\": {k}, \"q\": {{\"joint1\": {}}}}}\n",
                    0.1 * k as f64
                )
            };
            input.write_all(line.as_bytes()).unwrap();
            input.flush().unwrap();
            // The process is still running, its input open: the answer must
            // come now (a buffered answer would block this read forever).
            let mut answer = String::new();
            output.read_line(&mut answer).unwrap();
            let v: Value = serde_json::from_str(&answer).unwrap();
            assert_eq!(v["id"], k, "{args:?}: {answer}");
            assert!(v.get("error").is_none(), "{args:?}: {answer}");
        }
        drop(input);
        assert!(child.wait().unwrap().success(), "{args:?}");
    }
}
