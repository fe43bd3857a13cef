//! The flip-free step limit: the flip-avoiding line search of Smith and
//! Schaefer (2015) that the no-flip strategy and the polish are built on
//! (docs/DESIGN.md, "Flip-free maps").
//!
//! * [`max_injective_step`] — the largest step from a flip-free map toward a
//!   target that keeps every triangle positively oriented (Smith & Schaefer
//!   2015, *Bijective parameterization with free boundaries*, §4).
//! * [`signed_area_min`] — the smallest signed UV area, the check behind every
//!   "flip-free" claim here.

use crate::mesh::geometry::signed_area_2d;
use rayon::prelude::*;

/// Fraction of the distance to the first degenerate configuration that a step
/// may cover. Smith & Schaefer (2015) and libigl's flip-avoiding line search
/// use 0.8; 0.9 keeps more of the step and still leaves every triangle at
/// least 10 % of the way from collapse along the segment.
pub const STEP_SAFETY: f64 = 0.9;

/// Smallest t > 0 with A t² + B t + C = 0, for C > 0; `f64::INFINITY` when the
/// quadratic stays positive on (0, ∞).
///
/// Uses the cancellation-free form q = −(B + sign(B)·√(B² − 4AC))/2, roots
/// q/A and C/q, so a leading coefficient A → 0 degrades gracefully to the
/// linear root −C/B instead of dividing by a tiny A.
#[inline]
fn first_positive_root(a: f64, b: f64, c: f64) -> f64 {
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        // No real root: the sign never changes, and it is positive at t = 0.
        return f64::INFINITY;
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut t = f64::INFINITY;
    if a != 0.0 {
        let r = q / a;
        if r > 0.0 {
            t = t.min(r);
        }
    }
    if q != 0.0 {
        let r = c / q;
        if r > 0.0 {
            t = t.min(r);
        }
    }
    t
}

/// First t > 0 at which triangle (a, b, c) of `uv0 + t·(uv1 − uv0)` becomes
/// degenerate; 0 when it is not positively oriented at t = 0 already.
#[inline]
fn triangle_first_collapse(face: [u32; 3], uv0: &[[f64; 2]], uv1: &[[f64; 2]]) -> f64 {
    let [i, j, k] = face.map(|v| v as usize);
    let (a, b, c) = (uv0[i], uv0[j], uv0[k]);
    let d = |v: usize| [uv1[v][0] - uv0[v][0], uv1[v][1] - uv0[v][1]];
    let (da, db, dc) = (d(i), d(j), d(k));
    let e1 = [b[0] - a[0], b[1] - a[1]];
    let e2 = [c[0] - a[0], c[1] - a[1]];
    let f1 = [db[0] - da[0], db[1] - da[1]];
    let f2 = [dc[0] - da[0], dc[1] - da[1]];
    let cross = |p: [f64; 2], q: [f64; 2]| p[0] * q[1] - p[1] * q[0];
    // 2·area(t) = (e1 + t f1) × (e2 + t f2) = C + B t + A t².
    let c0 = cross(e1, e2);
    if !(c0 > 0.0) {
        return 0.0;
    }
    let b0 = cross(e1, f2) + cross(f1, e2);
    let a0 = cross(f1, f2);
    if !(a0.is_finite() && b0.is_finite()) {
        return 0.0;
    }
    first_positive_root(a0, b0, c0)
}

/// Largest step α ∈ [0, 1] such that every triangle of
/// `uv0 + t·(uv1 − uv0)` stays positively oriented for all t ∈ [0, α]
/// (Smith & Schaefer 2015, §4 "max step").
///
/// * `faces`: #F×3 vertex ids, counter-clockwise in a valid map.
/// * `uv0`: #V×2, the current map; it should be flip-free.
/// * `uv1`: #V×2, the target of the step.
///
/// Per triangle, twice the signed area along the segment is a quadratic in t;
/// its first positive root is where the triangle collapses. The step is the
/// minimum over triangles times [`STEP_SAFETY`], capped at 1. A triangle that
/// is not positive at t = 0 admits no step, so a start with a flipped or
/// degenerate face gives 0.
pub fn max_injective_step(faces: &[[u32; 3]], uv0: &[[f64; 2]], uv1: &[[f64; 2]]) -> f64 {
    assert_eq!(uv0.len(), uv1.len(), "max_injective_step: uv0 and uv1 must have the same length");
    let first = faces.par_iter().map(|&f| triangle_first_collapse(f, uv0, uv1)).reduce(|| f64::INFINITY, f64::min);
    (STEP_SAFETY * first).min(1.0)
}

/// Smallest twice-signed-area over `faces` of the map `uv` (#V×2); > 0 means
/// every face is positively oriented and non-degenerate.
pub fn signed_area_min(faces: &[[u32; 3]], uv: &[[f64; 2]]) -> f64 {
    faces
        .par_iter()
        .map(|f| {
            // Twice the area (the factor 2 is exact).
            let s = 2.0 * signed_area_2d(uv[f[0] as usize], uv[f[1] as usize], uv[f[2] as usize]);
            if s.is_nan() {
                f64::NEG_INFINITY
            } else {
                s
            }
        })
        .reduce(|| f64::INFINITY, f64::min)
}

/// `uv0 + α·(uv1 − uv0)`, #V×2.
pub(crate) fn lerp_map(uv0: &[[f64; 2]], uv1: &[[f64; 2]], alpha: f64) -> Vec<[f64; 2]> {
    uv0.iter().zip(uv1).map(|(p, q)| [p[0] + alpha * (q[0] - p[0]), p[1] + alpha * (q[1] - p[1])]).collect()
}
