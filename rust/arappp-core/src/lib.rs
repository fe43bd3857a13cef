//! # arappp-core
//!
//! ARAP++ mesh parameterization (Wang et al. 2016: Zhao Wang, Zhong-xuan Luo,
//! Jie-lin Zhang and Emil Saucan, *ARAP++: an extension of the local/global
//! approach to mesh parameterization*, Frontiers of Information Technology &
//! Electronic Engineering 17(6):501–515, 2016, doi:10.1631/FITEE.1500184). Section and equation numbers in this crate are the
//! paper's; grep for "Eq. (6)" or "§4.4" to find where each is built.
//!
//! Pure Rust, no Python: the `arappp-py` crate binds it.
//!
//! * [`arappp`] — one shot on a disk-topology mesh, per-vertex UVs.
//! * [`Solver`] — the same, split into precompute (factorization kept) and solve.
//! * [`unwrap`] — what a real mesh needs: seams, islands, pins; per-corner UVs.
//! * [`distortion`] — the §3.2 metrics of ANY per-corner UV map.
//! * [`overlaps`] — which UV islands of ANY per-corner map cross themselves.

// `!(a > b)` and `!(a <= b)` are deliberate: they are true when either side is NaN, which is how a NaN
// measure, determinant or step is sent down the rejecting branch. `partial_cmp` rewrites would flip that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

/// `FromStr` and `name()` for an option enum: the names the Python binding and the Blender operator use.
macro_rules! names {
    ($ty:ty, $what:literal, $($name:literal => $val:path),+ $(,)?) => {
        impl std::str::FromStr for $ty {
            type Err = $crate::error::MeshError;
            fn from_str(s: &str) -> Result<Self, $crate::error::MeshError> {
                match s {
                    $($name => Ok($val),)+
                    _ => Err($crate::error::MeshError::InvalidOption(format!(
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

pub mod error;

// The layers, bottom to top; each uses only the ones listed before it
// (docs/DESIGN.md, "Layers"; `tests/layers.rs` checks it).
pub mod analysis;
pub mod global;
pub mod injectivity;
pub mod local;
pub mod mesh;
pub mod methods;
pub mod pipeline;
pub mod strategies;

// The modules under their earlier, flat paths, for callers that name them so.
pub use analysis::{metrics, overlap};
pub use global::factor;
pub use injectivity::polish;
pub use local::{fitting, flatten, weights};
pub use mesh::{cut, cut_islands, cutgraph, face_islands, generate, geometry, io, topology};
pub use methods::{arap, init, lscm};
/// [`methods::solver`], with the one-shot [`arappp`] that was defined there.
pub mod solver {
    pub use crate::methods::solver::*;
    pub use crate::strategies::dispatch::{arappp, arappp_with_pins};
}
pub use pipeline::{charts, options, unwrap};
pub use strategies::{holes, noflip, pinstart};

pub use arap::{arap, Arap};
pub use charts::{unwrap_charts, ChartBound, Charts, DEFAULT_AREA_BOUND, DEFAULT_L2_BOUND};
pub use error::MeshError;
pub use holes::{arappp_multi_boundary, HoleFilling};
pub use lscm::{lscm, Lscm, LscmResult};
pub use methods::run::{DiskResult, IterationRecord, Timings};
pub use metrics::{distortion, distortion_per_vertex, Metrics};
pub use options::{Fitting, GlobalSystem, Holes, InitialMap, Options, Weights};
pub use overlap::{overlaps, uv_islands, IslandOverlap, Overlaps, UvIslands};
pub use pipeline::front_door::{unwrap, unwrap_grouped};
pub use solver::Solver;
pub use solver::SolverOptions;
pub use strategies::dispatch::{arappp, arappp_with_pins};
pub use strategies::StrategyOptions;
pub use topology::Topology;
pub use unwrap::{IslandReport, Pin, Unwrap};
