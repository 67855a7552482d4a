//! Progress of a planning run: the phases report their work and ask whether
//! to stop. The command line draws a bar from it; Python polls for Ctrl-C.

/// Reports the progress of long phases and asks whether to stop.
pub trait Progress: Sync {
    /// A phase of `total` work units begins.
    fn start(&self, phase: &str, total: u64);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// The phase is over.
    fn finish(&self);
    /// Whether the caller wants planning to stop.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Progress that reports nothing and never cancels.
pub struct Silent;

impl Progress for Silent {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}
