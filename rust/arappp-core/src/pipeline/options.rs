//! The front door's options: the options of every stage it drives, composed,
//! with defaults and `with_*` builders that reach the stage each belongs to.

use crate::error::MeshError;
use crate::methods::solver::SolverOptions;
use crate::strategies::StrategyOptions;

// The option vocabularies, each defined by the stage it configures (one path per item).
use crate::global::system::GlobalSystem;
use crate::local::fitting::Fitting;
use crate::local::weights::Weights;
use crate::methods::init::InitialMap;
use crate::strategies::holes::Holes;

/// Options of [`crate::unwrap()`], [`crate::arappp`] and every stage below them:
/// [`SolverOptions`] for Algorithm 1, inside [`StrategyOptions`] for the
/// strategy of each island, plus the automatic cut of the pipeline.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Options {
    pub strategy: StrategyOptions,
    /// Cut closed and higher-genus islands into disks.
    pub auto_cut: bool,
}

impl Options {
    /// The options of Algorithm 1.
    pub fn solver(&self) -> &SolverOptions {
        &self.strategy.solver
    }
    pub fn no_flip(&self) -> bool {
        self.strategy.no_flip
    }

    pub fn with_solver(mut self, solver: SolverOptions) -> Self {
        self.strategy.solver = solver;
        self
    }
    pub fn with_strategy(mut self, strategy: StrategyOptions) -> Self {
        self.strategy = strategy;
        self
    }
    pub fn with_weights(mut self, w: Weights) -> Self {
        self.strategy.solver.weights = w;
        self
    }
    pub fn with_fitting(mut self, f: Fitting) -> Self {
        self.strategy.solver.fitting = f;
        self
    }
    pub fn with_global_system(mut self, g: GlobalSystem) -> Self {
        self.strategy.solver.global_system = g;
        self
    }
    pub fn with_initial_map(mut self, m: InitialMap) -> Self {
        self.strategy.solver.initial_map = m;
        self
    }
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.strategy.solver.max_iterations = n;
        self
    }
    pub fn with_tolerance(mut self, t: f64) -> Self {
        self.strategy.solver.tolerance = t;
        self
    }
    pub fn with_stretch_theta(mut self, theta: Option<f64>) -> Self {
        self.strategy.solver.stretch_theta = theta;
        self
    }
    pub fn with_fixed_vertex(mut self, v: Option<u32>) -> Self {
        self.strategy.solver.fixed_vertex = v;
        self
    }
    pub fn with_max_restarts(mut self, n: usize) -> Self {
        self.strategy.solver.max_restarts = n;
        self
    }
    pub fn with_holes(mut self, h: Holes) -> Self {
        self.strategy.holes = h;
        self
    }
    pub fn with_no_flip(mut self, on: bool) -> Self {
        self.strategy.no_flip = on;
        self
    }
    pub fn with_auto_cut(mut self, on: bool) -> Self {
        self.auto_cut = on;
        self
    }

    /// Rejects option values no run could use.
    pub fn validate(&self) -> Result<(), MeshError> {
        self.strategy.solver.validate()
    }
}

impl AsRef<StrategyOptions> for Options {
    fn as_ref(&self) -> &StrategyOptions {
        &self.strategy
    }
}

impl AsRef<SolverOptions> for Options {
    fn as_ref(&self) -> &SolverOptions {
        &self.strategy.solver
    }
}
