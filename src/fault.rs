//! Fault injection for the writers' crash tests: `ROTORSWEEP_FAULT=POINT:N` aborts the process
//! (SIGABRT: no destructor, no flush, as a kill would) at the N-th time (1-based) the writer
//! reaches the named point. Points: `append` (a chunk's records written and synced, its journal
//! not yet committed), `rename` (before every rename of a temporary or partial file into place),
//! `unlink` (before a finished output's old manifest is removed). `ROTORSWEEP_PAUSE=POINT:FIFO`
//! holds the process at [`pause`] `POINT` until a writer has opened and closed the FIFO, so a
//! test can change files at that moment (points: `merge-checked`, every shard's data checked,
//! nothing copied yet). Unset: no cost beyond one environment read per process.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The fault asked for: (point, N).
fn wanted() -> Option<&'static (String, usize)> {
    static W: OnceLock<Option<(String, usize)>> = OnceLock::new();
    W.get_or_init(|| {
        let v = std::env::var("ROTORSWEEP_FAULT").ok()?;
        let (p, n) = v.split_once(':')?;
        Some((p.to_string(), n.parse().ok()?))
    })
    .as_ref()
}

/// The writer reached `point`: abort here if this is the asked-for hit.
pub fn point(point: &str) {
    static HITS: AtomicUsize = AtomicUsize::new(0);
    if let Some((p, n)) = wanted() {
        if p == point && HITS.fetch_add(1, Ordering::SeqCst) + 1 == *n {
            std::process::abort();
        }
    }
}

/// The writer reached `point`: when `ROTORSWEEP_PAUSE` is `POINT:FIFO` for it, wait here until a
/// writer of the FIFO has come and gone (read to its end).
pub fn pause(point: &str) {
    let Ok(v) = std::env::var("ROTORSWEEP_PAUSE") else { return };
    if let Some((p, fifo)) = v.split_once(':') {
        if p == point {
            let _ = std::fs::read(fifo);
        }
    }
}
