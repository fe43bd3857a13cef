//! Options of an ARAP++ run, with defaults and `with_*` builders.

use crate::error::MeshError;
use std::str::FromStr;

/// The five convex-combination weights of paper §3.1 / Table 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Weights {
    /// Tutte (1963): 1/d_i.
    Uniform,
    /// Floater (1997), from the flattened 1-ring; boundary rings get the two virtual nodes of §4.4.
    ShapePreserving,
    /// Floater (2003): (tan(α_{j-1}/2) + tan(α_j/2)) / |x_j − x_i|. The paper's choice (§5.1).
    MeanValue,
    /// Eck et al. (1995): cot β_ij + cot γ_ij. May be negative on obtuse meshes.
    Cotan,
    /// Desbrun et al. (2002): λ·conformal + (1 − λ)·authalic, λ = [`INTRINSIC_LAMBDA`].
    Intrinsic,
}

/// λ of the intrinsic weights (Desbrun et al. 2002). The paper does not give
/// it; 0.5 weighs the conformal (cotan) and authalic (χ) parts equally.
pub const INTRINSIC_LAMBDA: f64 = 0.5;

/// Family of the fitting matrix L (paper §4.2, Conclusions 1–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fitting {
    /// δ1 = δ2 = 1 (Conclusion 3): L is a rotation.
    Isometric,
    /// δ1 = δ2 = (σ1 + σ2)/2 (Conclusion 1): L is a similarity.
    Conformal,
    /// δ1 = δ, δ2 = 1/δ (Conclusion 2, Appendix): det L = 1.
    Authalic,
}

/// Which linear system the global phase solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GlobalSystem {
    /// Eq. (6) as written: row i comes from E(f_i) alone. Not symmetric for
    /// mean-value weights; sparse LU. The default: it gives equal or lower
    /// area distortion and fewer flips than the symmetric minimiser of W
    /// (docs/DESIGN.md, "Paper readings", and the benchmark example).
    Eq6,
    /// The exact minimiser of W = Σ E(f_i) over q for fixed L: a symmetric
    /// Laplacian with weights ω_ij + ω_ji; sparse Cholesky.
    Symmetric,
    /// [`GlobalSystem::Eq6`] on islands up to [`LARGE_ISLAND_FACES`] faces,
    /// [`GlobalSystem::Symmetric`] above. faer's sparse LU sizes its work by
    /// the George–Ng bound (the Cholesky structure of AᵀA), so Eq. (6)'s LU
    /// costs 3× the Cholesky at 130k faces and 6× at 1M (`examples/phases`:
    /// 0.41 vs 0.13 s, 10.3 vs 1.7 s), while on the islands where that matters
    /// the two systems reach the same distortion to within a few percent.
    Auto,
}

/// Islands with more faces than this take the fast path of the `Auto`
/// options: [`GlobalSystem::Symmetric`] (one Cholesky instead of an LU) and
/// the symmetrised shape-preserving start (one Cholesky instead of an LU and
/// an LSCM). Below it every factorization costs under about 0.3 s and the
/// paper's Eq. (6) with the best start is kept.
pub const LARGE_ISLAND_FACES: usize = 100_000;

impl GlobalSystem {
    /// The system an island of `faces` faces solves: `Auto` resolved.
    pub fn resolve(self, faces: usize) -> GlobalSystem {
        match self {
            GlobalSystem::Auto if faces > LARGE_ISLAND_FACES => GlobalSystem::Symmetric,
            GlobalSystem::Auto => GlobalSystem::Eq6,
            s => s,
        }
    }
}

/// How several boundary loops are handled (paper §4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Holes {
    /// Approach 2: a virtual node fills every hole, removed afterwards.
    VirtualNodes,
    /// Approach 1: initialise with LSCM, then iterate Eq. (6).
    LscmInit,
}

/// The start S*_0 of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InitialMap {
    /// §4.2: Floater's shape-preserving map with the boundary on a circle.
    /// Flip-free by Tutte's theorem, but far from a nearly developable
    /// patch's shape, from which local/global iterations converge slowly
    /// (a planar notched disk: angle/area 0.067/0.101 after 5 iterations).
    ShapePreserving,
    /// LSCM (Lévy et al. 2002), free boundary. Exact on developable patches,
    /// but may fold (three_peaks: 30 flipped faces).
    Lscm,
    /// LSCM when it is flip-free and its area distortion is below that of
    /// Floater's map, Floater's map otherwise: the start stays flip-free
    /// (the no-flip strategy relies on that) and near-developable islands
    /// start near their solution (the planar disk: 0/0 after 1 iteration).
    /// Islands above [`LARGE_ISLAND_FACES`] faces take
    /// [`InitialMap::ShapePreservingSymmetric`]: there the LSCM solve costs
    /// more than it gives (a smooth 1M-face bump: +5 s, final area distortion
    /// changed by < 1e-4), and the islands that gain most from LSCM (an
    /// artist's small, nearly flat seam islands) are far smaller.
    Auto,
    /// Floater's shape-preserving weights made symmetric, (ω_ij + ω_ji)/2,
    /// boundary on the same circle. Still a convex combination with positive
    /// weights, so still a bijection (Floater 2003) — one sparse Cholesky
    /// instead of the LU of Floater's own non-symmetric system.
    ShapePreservingSymmetric,
}

/// Options of [`crate::Solver`] and [`crate::pipeline::unwrap`].
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub weights: Weights,
    pub fitting: Fitting,
    pub global_system: GlobalSystem,
    /// The start of the iterations; the paper's is [`InitialMap::ShapePreserving`].
    pub initial_map: InitialMap,
    /// Upper bound on local/global iterations (§4.3: "less than five" suffices).
    pub max_iterations: usize,
    /// Stop when both angle and area distortion change by less than this (§4.3).
    pub tolerance: f64,
    /// Exponent θ of the stretch operator, Eq. (7); `None` runs plain Eq. (6).
    pub stretch_theta: Option<f64>,
    pub holes: Holes,
    /// Vertex to hold fixed in the global phase; `None` picks one (§4.3).
    pub fixed_vertex: Option<u32>,
    /// Restarts with another fixed vertex when flips remain (§4.3).
    pub max_restarts: usize,
    /// Cut closed and higher-genus islands into disks.
    pub auto_cut: bool,
    /// Guarantee a flip-free map.
    pub no_flip: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            weights: Weights::MeanValue,
            fitting: Fitting::Isometric,
            global_system: GlobalSystem::Eq6,
            initial_map: InitialMap::ShapePreserving,
            max_iterations: 5,
            tolerance: 1e-3,
            stretch_theta: None,
            holes: Holes::VirtualNodes,
            fixed_vertex: None,
            max_restarts: 2,
            auto_cut: false,
            no_flip: false,
        }
    }
}

impl Options {
    pub fn with_weights(mut self, w: Weights) -> Self {
        self.weights = w;
        self
    }
    pub fn with_fitting(mut self, f: Fitting) -> Self {
        self.fitting = f;
        self
    }
    pub fn with_global_system(mut self, g: GlobalSystem) -> Self {
        self.global_system = g;
        self
    }
    pub fn with_initial_map(mut self, m: InitialMap) -> Self {
        self.initial_map = m;
        self
    }
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    pub fn with_tolerance(mut self, t: f64) -> Self {
        self.tolerance = t;
        self
    }
    pub fn with_stretch_theta(mut self, theta: Option<f64>) -> Self {
        self.stretch_theta = theta;
        self
    }
    pub fn with_holes(mut self, h: Holes) -> Self {
        self.holes = h;
        self
    }
    pub fn with_fixed_vertex(mut self, v: Option<u32>) -> Self {
        self.fixed_vertex = v;
        self
    }
    pub fn with_max_restarts(mut self, n: usize) -> Self {
        self.max_restarts = n;
        self
    }
    pub fn with_auto_cut(mut self, on: bool) -> Self {
        self.auto_cut = on;
        self
    }
    pub fn with_no_flip(mut self, on: bool) -> Self {
        self.no_flip = on;
        self
    }

    /// Rejects option values no run could use.
    pub fn validate(&self) -> Result<(), MeshError> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(MeshError::InvalidOption(format!("tolerance must be finite and >= 0, got {}", self.tolerance)));
        }
        if let Some(t) = self.stretch_theta {
            if !t.is_finite() {
                return Err(MeshError::InvalidOption(format!("stretch_theta must be finite, got {t}")));
            }
        }
        Ok(())
    }
}

macro_rules! names {
    ($ty:ty, $what:literal, $($name:literal => $val:path),+ $(,)?) => {
        impl FromStr for $ty {
            type Err = MeshError;
            fn from_str(s: &str) -> Result<Self, MeshError> {
                match s {
                    $($name => Ok($val),)+
                    _ => Err(MeshError::InvalidOption(format!(
                        concat!("unknown ", $what, " {:?}; expected one of {:?}"), s, [$($name),+]))),
                }
            }
        }
        impl $ty {
            /// The name used by the Python binding and the Blender operator.
            pub fn name(self) -> &'static str {
                match self { $($val => $name,)+ }
            }
        }
    };
}

names!(Weights, "weights",
    "uniform" => Weights::Uniform,
    "shape_preserving" => Weights::ShapePreserving,
    "mean_value" => Weights::MeanValue,
    "cotan" => Weights::Cotan,
    "intrinsic" => Weights::Intrinsic);
names!(Fitting, "fitting",
    "isometric" => Fitting::Isometric,
    "conformal" => Fitting::Conformal,
    "authalic" => Fitting::Authalic);
names!(GlobalSystem, "global system",
    "eq6" => GlobalSystem::Eq6,
    "symmetric" => GlobalSystem::Symmetric,
    "auto" => GlobalSystem::Auto);
names!(InitialMap, "initial map",
    "shape_preserving" => InitialMap::ShapePreserving,
    "lscm" => InitialMap::Lscm,
    "auto" => InitialMap::Auto,
    "shape_preserving_symmetric" => InitialMap::ShapePreservingSymmetric);
names!(Holes, "holes",
    "virtual_nodes" => Holes::VirtualNodes,
    "lscm_init" => Holes::LscmInit);
