//! Watching long work on shapes (bakes, meshes) from its worker threads:
//! how far it has got, and whether to stop.

/// Told the fraction of the work done (0 to 1) as it goes, and asked
/// between pieces of work (boxes of nodes) whether to stop; work that stops
/// returns its crate's `Cancelled` error, never a partial result. Any
/// `Fn(f32) + Sync` closure is a watch that never stops.
pub trait Watch: Sync {
    /// The fraction of the work that is done.
    fn progress(&self, _fraction: f32) {}
    /// Whether to stop now.
    fn stop(&self) -> bool {
        false
    }
}

impl<F: Fn(f32) + Sync> Watch for F {
    fn progress(&self, fraction: f32) {
        self(fraction);
    }
}
