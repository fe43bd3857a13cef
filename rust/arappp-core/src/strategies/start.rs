//! The flip-free start of the no-flip strategy when the Tutte/Floater map is
//! bijective on paper but collapsed in floating point (docs/DESIGN.md,
//! "Flip-free maps").
//!
//! A convex-combination map with positive weights onto a convex boundary is a
//! bijection (Tutte 1963, Floater 2003) — for a disk, and for a genus-0 island
//! with holes once every hole is capped (§4.5's virtual nodes, whose caps are
//! dropped afterwards). But on a nearly closed island, or one with long
//! protrusions, the map shrinks whole regions geometrically: on the largest
//! island of `real/ogre.obj` (51,988 faces, 8 small boundary loops) the
//! smallest UV triangle of Floater's map is 7e-24 of the mean and 23,913
//! faces are below the metrics' degeneracy threshold
//! ([`DEGENERATE_RELATIVE_AREA`]). Such a map is flip-free, yet every map the
//! strategy measures from it counts as degenerate, and a polish from it stops
//! before it has inflated the collapsed regions.
//!
//! So the start is made well-conditioned before the stages start from it:
//! rounds of the symmetric-Dirichlet polish, every step capped by the
//! flip-avoiding line search, until every triangle's UV area is at least
//! [`START_RELATIVE_AREA`] of the mean. Every iterate stays flip-free, so the
//! start is still a bijective map of the capped disk. A start that has no
//! collapsed triangle is returned as it is (`None`), so the islands whose
//! start was fine keep their maps bit for bit.

use crate::analysis::metrics::DEGENERATE_RELATIVE_AREA;
use crate::error::MeshError;
use crate::injectivity::polish::{polish_with_system, PolishOptions, PolishSystem};
use crate::mesh::geometry::signed_area_2d;
use rayon::prelude::*;
use std::time::Instant;

/// Smallest UV area of a conditioned start, as a fraction of the mean UV
/// area: four orders of magnitude above the metrics' degeneracy threshold, so
/// the stages after it have room before anything counts as degenerate.
pub const START_RELATIVE_AREA: f64 = 1e4 * DEGENERATE_RELATIVE_AREA;

/// Polish iterations of one inflation round; the condition is checked after each.
pub const ROUND_ITERATIONS: usize = 25;

/// Inflation rounds before giving up (the last iterate is still returned:
/// it is flip-free, and the stages after it judge it).
pub const MAX_ROUNDS: usize = 16;

/// UV triangles (of `faces`, `uv` V×2) whose area is below
/// `relative` × the mean |UV area|, or not positive: the faces a start must
/// not have. Faces on no finite area count too.
pub fn collapsed_faces(faces: &[[u32; 3]], uv: &[[f64; 2]], relative: f64) -> usize {
    let area = |f: &[u32; 3]| signed_area_2d(uv[f[0] as usize], uv[f[1] as usize], uv[f[2] as usize]);
    // Summed in face order, so the floor (and what counts as collapsed) is the same at any thread count.
    let total: f64 = faces.iter().map(area).map(f64::abs).filter(|a| a.is_finite()).sum();
    let floor = relative * total / faces.len().max(1) as f64;
    faces.par_iter().filter(|f| !(area(f) > floor)).count()
}

/// A well-conditioned flip-free start from the flip-free `start` (V×2) of
/// `faces` (F×3) over `positions` (V×3), `fixed` vertices held where `start`
/// has them; `None` when `start` needs nothing (no triangle the metrics would
/// call degenerate) or is not flip-free (nothing here can mend a fold).
///
/// Returns the first iterate whose every triangle is at least
/// [`START_RELATIVE_AREA`] of the mean, else the last one after
/// [`MAX_ROUNDS`] rounds or once a round no longer lowers the energy.
pub fn conditioned_start(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    fixed: &[u32],
    start: &[[f64; 2]],
) -> Result<Option<Vec<[f64; 2]>>, MeshError> {
    if faces.is_empty() || collapsed_faces(faces, start, DEGENERATE_RELATIVE_AREA) == 0 {
        return Ok(None);
    }
    if faces.iter().any(|f| !(signed_area_2d(start[f[0] as usize], start[f[1] as usize], start[f[2] as usize]) > 0.0)) {
        return Ok(None);
    }
    // No early stop on a small relative decrease: from a collapsed start one
    // iteration can gain little while the collapsed regions are still inflating.
    let round = PolishOptions { max_iterations: ROUND_ITERATIONS, tolerance: 0.0, ..PolishOptions::default() };
    let mut system = PolishSystem::new(positions, faces)?;
    let mut uv = start.to_vec();
    let mut last_energy = f64::INFINITY;
    for _ in 0..MAX_ROUNDS {
        let report = polish_with_system(&mut system, positions, faces, fixed, &mut uv, &round, Instant::now())?;
        if collapsed_faces(faces, &uv, START_RELATIVE_AREA) == 0 {
            break;
        }
        let energy = report.energy.last().copied().unwrap_or(f64::INFINITY);
        if !(energy < last_energy) {
            break;
        }
        last_energy = energy;
    }
    Ok(Some(uv))
}
