//! One disk: plain ARAP++ ([`Solver`]), or the flip-free strategy when asked.

use crate::error::MeshError;
use crate::global::system::Pin;
use crate::mesh::topology::Topology;
use crate::methods::run::DiskResult;
use crate::methods::solver::Solver;
use crate::strategies::noflip::arappp_no_flip_with_topology;
use crate::strategies::StrategyOptions;

/// ARAP++ on a disk (`topology` built for `faces`, if the caller has it):
/// Algorithm 1 with the §4.3 restarts, or with `options.no_flip` the
/// flip-free strategy of [`crate::strategies::noflip`].
pub fn arappp_disk(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    topology: Option<Topology>,
    pins: &[Pin],
    options: &StrategyOptions,
) -> Result<DiskResult, MeshError> {
    if options.no_flip {
        return arappp_no_flip_with_topology(positions, faces, topology, pins, &options.solver, options.discards_overlap);
    }
    Solver::with_topology(positions, faces, topology, pins, &options.solver)?.solve()
}
