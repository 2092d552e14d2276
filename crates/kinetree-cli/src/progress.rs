//! A progress bar on stderr for long runs: shown only when stderr is a
//! terminal and the run has lasted a second, redrawn ten times a second,
//! erased when the run ends.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub struct Bar {
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Bar {
    /// Watches `counter` go from 0 to `total` (`what` names the unit).
    pub fn start(counter: Arc<AtomicUsize>, total: usize, what: &'static str) -> Bar {
        let done = Arc::new(AtomicBool::new(false));
        if !std::io::stderr().is_terminal() || total == 0 {
            return Bar { done, thread: None };
        }
        let flag = done.clone();
        let thread = std::thread::spawn(move || {
            let t0 = Instant::now();
            let mut drawn = false;
            while !flag.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(100));
                let elapsed = t0.elapsed().as_secs_f64();
                if elapsed < 1.0 || flag.load(Ordering::Relaxed) {
                    continue;
                }
                let n = counter.load(Ordering::Relaxed).min(total);
                let f = n as f64 / total as f64;
                let filled = (f * 30.0) as usize;
                let eta = if n > 0 { elapsed * (1.0 - f) / f } else { 0.0 };
                let _ = write!(
                    std::io::stderr(),
                    "\r[{}{}] {:5.1}% {n} {what}, {:.1} s left ",
                    "#".repeat(filled),
                    ".".repeat(30 - filled),
                    100.0 * f,
                    eta
                );
                drawn = true;
            }
            if drawn {
                let _ = write!(std::io::stderr(), "\r{}\r", " ".repeat(79));
            }
        });
        Bar {
            done,
            thread: Some(thread),
        }
    }

    pub fn finish(mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
