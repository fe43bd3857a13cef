//! What a run of a method on one disk returns: the map, its metrics, the
//! per-iteration history and the time per phase.

use crate::analysis::metrics::Metrics;

/// One local/global iteration as recorded in [`DiskResult::history`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// 0 is the initial map, 1.. the iterations.
    pub iteration: usize,
    pub metrics: Metrics,
    /// Global energy W = Σ E(f_i) (§4.3) of this map, with L fitted to it.
    pub energy: f64,
}

/// Seconds spent per phase.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    pub setup: f64,
    pub factorization: f64,
    pub local: f64,
    pub solve: f64,
    /// The start map (Floater's map, LSCM or both), part of `setup`; it
    /// overlaps the first factorization, which runs beside it.
    pub start_map: f64,
    /// No-flip stages ([`crate::strategies::noflip`]), each 0 when it did not run: the
    /// §4.6 θ search, the guarded iterations, the symmetric-Dirichlet
    /// polish, and the L²-stretch and blended polishes.
    pub theta_search: f64,
    pub guarded: f64,
    pub polish: f64,
    pub stretch_polish: f64,
    pub total: f64,
}

impl Timings {
    pub fn add(&mut self, o: &Timings) {
        self.setup += o.setup;
        self.factorization += o.factorization;
        self.local += o.local;
        self.solve += o.solve;
        self.start_map += o.start_map;
        self.theta_search += o.theta_search;
        self.guarded += o.guarded;
        self.polish += o.polish;
        self.stretch_polish += o.stretch_polish;
        self.total += o.total;
    }
}

/// Result of ARAP++ on a disk.
#[derive(Debug, Clone)]
pub struct DiskResult {
    /// UV of every vertex, V×2.
    pub uv: Vec<[f64; 2]>,
    pub metrics: Metrics,
    pub history: Vec<IterationRecord>,
    /// The vertex held fixed in the global phase (§4.3); the first pin when pins are given.
    pub fixed_vertex: u32,
    /// How many times the run restarted with another fixed vertex (§4.3).
    pub restarts: usize,
    pub timings: Timings,
}
