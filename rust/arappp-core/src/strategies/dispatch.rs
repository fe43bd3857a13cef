//! One island as it is: a disk, or genus 0 with several boundary loops
//! (§4.5), each to its strategy.

use crate::error::MeshError;
use crate::global::system::Pin;
use crate::mesh::topology::{check_positions, Topology};
use crate::methods::run::DiskResult;
use crate::strategies::disk::arappp_disk;
use crate::strategies::holes::arappp_multi_boundary_with_topology;
use crate::strategies::StrategyOptions;

/// One-shot ARAP++ (Algorithm 1): per-vertex UVs (V×2) of a disk, or of a
/// genus-0 mesh with several boundary loops through §4.5
/// ([`crate::strategies::holes`]); with `options.no_flip`, the flip-free strategy of
/// [`crate::strategies::noflip`].
pub fn arappp(positions: &[[f64; 3]], faces: &[[u32; 3]], options: &impl AsRef<StrategyOptions>) -> Result<DiskResult, MeshError> {
    arappp_with_pins(positions, faces, &[], options)
}

/// One-shot ARAP++ with pinned vertices as hard constraints; the single
/// entry point that dispatches on the boundary count and `no_flip`.
pub fn arappp_with_pins(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    pins: &[Pin],
    options: &impl AsRef<StrategyOptions>,
) -> Result<DiskResult, MeshError> {
    check_positions(positions)?;
    let topo = Topology::new(positions.len(), faces)?;
    arappp_with_topology(positions, faces, topo, pins, options.as_ref())
}

/// [`arappp_with_pins`] with the topology of `faces` already built.
pub(crate) fn arappp_with_topology(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    topo: Topology,
    pins: &[Pin],
    options: &StrategyOptions,
) -> Result<DiskResult, MeshError> {
    let loops = topo.boundary_loops.len();
    if loops > 1 {
        if let Some(&(vertex, uv)) = pins.first() {
            let reason = format!(
                "pins on an island with {loops} boundary loops (§4.5 holes) are not supported here; unwrap() cuts such an island \
                 open between its holes, or add a seam from each hole to the outer boundary"
            );
            return Err(MeshError::InvalidPin { index: 0, vertex, uv, reason });
        }
        return arappp_multi_boundary_with_topology(positions, faces, &topo, options);
    }
    arappp_disk(positions, faces, Some(topo), pins, options)
}
