//! The five convex-combination weights of §3.1 (Table 1), with the boundary
//! treatment of §4.4. Weights are per slot (see [`crate::local::flatten`]) and sum
//! to 1 at every vertex.
//!
//! At a boundary vertex the endpoints j_0 and j_{d−1} have one adjacent ring
//! triangle; mean-value, cotan and intrinsic weights use that one side only
//! (§4.4, item 3). Shape-preserving weights insert two virtual nodes in the
//! boundary gap (§4.4, item 2), compute Floater's weights on the closed
//! polygon, then drop the virtual nodes' weights and renormalise (the paper
//! does not say where their weight goes; dropping it keeps the row a convex
//! combination of real neighbours).
//!
//! A vertex whose weights do not sum to a positive finite number (cotan on
//! very obtuse rings) falls back to mean-value weights, which are always
//! positive.

use crate::local::flatten::RingGeometry;
use crate::mesh::topology::Topology;
use std::f64::consts::PI;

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

names!(Weights, "weights",
    "uniform" => Weights::Uniform,
    "shape_preserving" => Weights::ShapePreserving,
    "mean_value" => Weights::MeanValue,
    "cotan" => Weights::Cotan,
    "intrinsic" => Weights::Intrinsic);

/// Normalised weights ω_ij of every slot.
pub fn ring_weights(kind: Weights, topo: &Topology, geom: &RingGeometry, flat: &[[f64; 2]]) -> Vec<f64> {
    let mut w = vec![0.0; topo.ring_vertices.len()];
    for i in 0..topo.vertex_count {
        let (a, b) = (topo.ring_offsets[i] as usize, topo.ring_offsets[i + 1] as usize);
        if a == b {
            continue;
        }
        let out = &mut w[a..b];
        match kind {
            Weights::Uniform => out.fill(1.0),
            Weights::MeanValue => mean_value(geom, a, b, out),
            Weights::Cotan => cotan(geom, a, b, out),
            Weights::Intrinsic => intrinsic(geom, a, b, out),
            Weights::ShapePreserving => shape_preserving(&flat[a..b], topo.is_boundary[i], out),
        }
        if !normalise(out) {
            mean_value(geom, a, b, out);
            normalise(out);
        }
    }
    w
}

fn normalise(w: &mut [f64]) -> bool {
    let s: f64 = w.iter().sum();
    if !(s.is_finite() && s > 0.0) {
        return false;
    }
    w.iter_mut().for_each(|x| *x /= s);
    true
}

/// Angle of ring triangle t−1 at x_i for spoke t (NaN side → 0 contribution).
#[inline]
fn prev_wedge(geom: &RingGeometry, a: usize, b: usize, s: usize) -> Option<f64> {
    let prev = if s > a { s - 1 } else { b - 1 };
    (!geom.opposite_prev[s].is_nan()).then(|| geom.wedge_angle[prev])
}

/// Floater (2003): ω_ij ∝ (tan(α_{j−1}/2) + tan(α_j/2)) / ‖x_j − x_i‖.
fn mean_value(geom: &RingGeometry, a: usize, b: usize, out: &mut [f64]) {
    for s in a..b {
        let mut t = 0.0;
        if !geom.opposite_next[s].is_nan() {
            t += (0.5 * geom.wedge_angle[s]).tan();
        }
        if let Some(ap) = prev_wedge(geom, a, b, s) {
            t += (0.5 * ap).tan();
        }
        out[s - a] = t / geom.spoke_length[s];
    }
}

#[inline]
fn cot(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        1.0 / x.tan()
    }
}

/// Eck et al. (1995), the discrete conformal (Dirichlet) weights of Eq. (3):
/// ω_ij ∝ cot α_ij + cot β_ij, the angles opposite edge (i, j).
fn cotan(geom: &RingGeometry, a: usize, b: usize, out: &mut [f64]) {
    for s in a..b {
        out[s - a] = cot(geom.opposite_next[s]) + cot(geom.opposite_prev[s]);
    }
}

/// Desbrun et al. (2002) intrinsic weights: λ·(conformal) + (1 − λ)·(authalic),
/// each part normalised first. The authalic (χ) part is
/// (cot γ_ij + cot δ_ij)/‖x_i − x_j‖², γ and δ the angles at x_j
/// (as in CGAL's Discrete_authalic_parameterizer_3). λ = [`INTRINSIC_LAMBDA`].
fn intrinsic(geom: &RingGeometry, a: usize, b: usize, out: &mut [f64]) {
    let d = b - a;
    let mut conf = vec![0.0; d];
    cotan(geom, a, b, &mut conf);
    let mut auth: Vec<f64> =
        (a..b).map(|s| (cot(geom.at_spoke_next[s]) + cot(geom.at_spoke_prev[s])) / geom.spoke_length[s].powi(2)).collect();
    let ok_c = normalise(&mut conf);
    let ok_a = normalise(&mut auth);
    for k in 0..d {
        out[k] = match (ok_c, ok_a) {
            (true, true) => INTRINSIC_LAMBDA * conf[k] + (1.0 - INTRINSIC_LAMBDA) * auth[k],
            (true, false) => conf[k],
            (false, true) => auth[k],
            (false, false) => f64::NAN,
        };
    }
}

/// Floater (1997) shape-preserving weights of the flattened ring `p`
/// (origin = p_i). For each spoke l, the ray from p_l through the origin
/// leaves the polygon through an edge (p_r, p_{r+1}); the barycentric
/// coordinates of the origin in (p_l, p_r, p_{r+1}) are added to the three
/// weights; the sums are averaged.
fn shape_preserving(p: &[[f64; 2]], boundary: bool, out: &mut [f64]) {
    let d = p.len();
    let mut poly: Vec<[f64; 2]> = p.to_vec();
    if boundary {
        // §4.4: two virtual nodes m_j, m_k split the gap from p_{d−1} back to
        // p_0 into three equal angles, at the mean spoke length.
        let ang = |q: [f64; 2]| q[1].atan2(q[0]).rem_euclid(2.0 * PI);
        let fan = ang(p[d - 1]);
        let gap = 2.0 * PI - fan;
        let r = p.iter().map(|q| (q[0] * q[0] + q[1] * q[1]).sqrt()).sum::<f64>() / d as f64;
        for k in 1..=2 {
            let phi = fan + gap * k as f64 / 3.0;
            poly.push([r * phi.cos(), r * phi.sin()]);
        }
    }
    let m = poly.len();
    let mut acc = vec![0.0; m];
    let area = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    let o = [0.0, 0.0];
    for l in 0..m {
        for k in 1..m - 1 {
            let r = (l + k) % m;
            let r1 = (r + 1) % m;
            if r1 == l {
                continue;
            }
            let (pl, pr, pr1) = (poly[l], poly[r], poly[r1]);
            let total = area(pl, pr, pr1);
            if total.abs() < 1e-300 {
                continue;
            }
            let bl = area(o, pr, pr1) / total;
            let br = area(pl, o, pr1) / total;
            let br1 = area(pl, pr, o) / total;
            let tol = -1e-12;
            if bl >= tol && br >= tol && br1 >= tol {
                acc[l] += bl.max(0.0);
                acc[r] += br.max(0.0);
                acc[r1] += br1.max(0.0);
                break;
            }
        }
    }
    out.copy_from_slice(&acc[..d]);
}
