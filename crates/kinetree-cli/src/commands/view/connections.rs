//! A cap on open connections. Each has a thread; when the cap is reached a
//! new connection closes the longest-idle kept-alive one (a browser simply
//! opens another), and only when none is idle is it turned away with 503.

use std::net::{Shutdown, TcpStream};
use std::sync::{Arc, Mutex};

/// The most connections served at once (each holds two file descriptors);
/// fewer where the open-files limit is low.
pub const MAX_CONNECTIONS: usize = 128;
/// File descriptors kept for what is not a connection (the listener, the
/// model's files, the standard streams).
const RESERVED_FILES: usize = 32;

struct Slot {
    id: u64,
    /// A handle to shut the connection down from the accepting thread.
    stream: TcpStream,
    /// Waiting for its next request (since `since`), not reading or answering one.
    idle: bool,
    since: u64,
}

#[derive(Default)]
struct Table {
    slots: Vec<Slot>,
    next_id: u64,
    clock: u64,
}

/// The open connections, shared by the acceptor and the connection threads.
#[derive(Clone)]
pub struct Connections {
    table: Arc<Mutex<Table>>,
    cap: usize,
}

/// A connection's place in the table; dropping it frees the place.
pub struct Ticket {
    id: u64,
    connections: Connections,
}

impl Connections {
    /// A table sized to [`MAX_CONNECTIONS`] and to this process's open-files limit.
    pub fn new() -> Connections {
        let by_limit =
            open_files_limit().map_or(MAX_CONNECTIONS, |n| n.saturating_sub(RESERVED_FILES) / 2);
        Connections {
            table: Arc::default(),
            cap: by_limit.clamp(1, MAX_CONNECTIONS),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Table> {
        self.table.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A place for `stream`, making room by closing the longest-idle
    /// connection at the cap; `None` when every connection is busy.
    pub fn admit(&self, stream: &TcpStream) -> Option<Ticket> {
        let handle = stream.try_clone().ok()?;
        let mut t = self.lock();
        if t.slots.len() >= self.cap && !close_longest_idle(&mut t) {
            return None;
        }
        t.next_id += 1;
        t.clock += 1;
        let (id, since) = (t.next_id, t.clock);
        t.slots.push(Slot {
            id,
            stream: handle,
            idle: true,
            since,
        });
        Some(Ticket {
            id,
            connections: self.clone(),
        })
    }

    pub fn len(&self) -> usize {
        self.lock().slots.len()
    }

    /// Closes the longest-idle connection (when `accept()` runs out of
    /// files); false when none is idle.
    pub fn close_idle(&self) -> bool {
        close_longest_idle(&mut self.lock())
    }
}

fn close_longest_idle(t: &mut Table) -> bool {
    let oldest = t
        .slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.idle)
        .min_by_key(|(_, s)| s.since)
        .map(|(i, _)| i);
    let Some(oldest) = oldest else {
        return false;
    };
    let slot = t.slots.swap_remove(oldest);
    // Its thread sees the end of the stream and goes.
    let _ = slot.stream.shutdown(Shutdown::Both);
    true
}

/// The soft open-files limit, from `/proc/self/limits` (Linux); `None` elsewhere.
fn open_files_limit() -> Option<usize> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with("Max open files"))?;
    line.split_whitespace().nth(3)?.parse().ok()
}

impl Ticket {
    /// Marks the connection idle (between requests) or busy.
    pub fn set_idle(&self, idle: bool) {
        let mut t = self.connections.lock();
        t.clock += 1;
        let clock = t.clock;
        if let Some(s) = t.slots.iter_mut().find(|s| s.id == self.id) {
            s.idle = idle;
            s.since = clock;
        }
    }
}

impl Drop for Ticket {
    fn drop(&mut self) {
        let mut t = self.connections.lock();
        if let Some(i) = t.slots.iter().position(|s| s.id == self.id) {
            t.slots.swap_remove(i);
        }
    }
}
