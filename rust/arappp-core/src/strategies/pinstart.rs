//! A flip-free start that holds the pins exactly, for the no-flip path.
//!
//! The solver moves its (flip-free) initial map onto the pins by an affine
//! map or a similarity and then sets each pinned vertex to its pin
//! ([`crate::Solver::unsnapped_initial_uv`] is the map before that). When a
//! pin is far from where the fitted map put it, setting it folds the faces
//! around it, and every flip-free stage needs a flip-free start. So the pins
//! are moved there instead: each round moves them as far towards their pins
//! as keeps every face positive ([`max_injective_step`], less a margin), then
//! the symmetric-Dirichlet polish, holding them, relaxes the faces around
//! them, which makes room for the next round. Pins that can be reached
//! without a fold are reached in a few rounds; pins mirrored against the
//! surface admit no flip-free map, and the rounds stall.

use crate::error::MeshError;
use crate::global::system::Pin;
use crate::injectivity::polish::{polish_with_system, PolishOptions, PolishSystem};
use crate::injectivity::step::{lerp_map, max_injective_step, signed_area_min};

/// Rounds of move-then-relax before giving up.
pub const MAX_ROUNDS: usize = 40;
/// Fraction of the injective step taken per round, so no face reaches zero area.
const STEP_FRACTION: f64 = 0.8;
/// Polish iterations per round: enough to relax the rings around the pins.
const RELAX_ITERATIONS: usize = 8;

/// A flip-free map of `faces` with every pin exactly at its UV, moved from
/// the flip-free `start`; `None` when `start` is not flip-free or the pins
/// are still not reached after [`MAX_ROUNDS`] (they may admit no flip-free
/// map at all).
pub fn flip_free_pinned_start(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    pins: &[Pin],
    start: &[[f64; 2]],
) -> Result<Option<Vec<[f64; 2]>>, MeshError> {
    if pins.is_empty() || !(signed_area_min(faces, start) > 0.0) {
        return Ok(None);
    }
    let fixed: Vec<u32> = pins.iter().map(|p| p.0).collect();
    let relax = PolishOptions { max_iterations: RELAX_ITERATIONS, rescale: false, ..PolishOptions::default() };
    let mut current = start.to_vec();
    // Made on the first round that needs it: pins reached at once need none.
    let mut system: Option<PolishSystem> = None;
    for _ in 0..MAX_ROUNDS {
        let mut target = current.clone();
        for &(v, uv) in pins {
            target[v as usize] = uv;
        }
        let alpha = max_injective_step(faces, &current, &target);
        if alpha >= 1.0 && signed_area_min(faces, &target) > 0.0 {
            return Ok(Some(target));
        }
        if !(alpha > 1e-9) {
            return Ok(None);
        }
        current = lerp_map(&current, &target, STEP_FRACTION * alpha);
        let system = match &mut system {
            Some(system) => system,
            None => system.insert(PolishSystem::new(positions, faces)?),
        };
        polish_with_system(system, positions, faces, &fixed, &mut current, &relax, std::time::Instant::now())?;
    }
    Ok(None)
}
