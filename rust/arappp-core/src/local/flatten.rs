//! Per-slot ring geometry and the local flattening of §4.2 / §4.4.
//!
//! A *slot* is one spoke of one vertex's ring: slot `s` of vertex `i` lies in
//! `topology.ring_offsets[i]..ring_offsets[i+1]`, spoke `t = s − offset`. The
//! ring triangle `t` lies between spoke `t` and spoke `t+1`.

use crate::mesh::geometry::{corner_lengths, mollify};
use crate::mesh::topology::{Topology, NO_FACE};
use std::f64::consts::PI;

/// Largest angle sum a flattened *boundary* fan keeps. The paper does not say
/// what to do when a boundary fan's 3D angles add up to 2π or more (a saddle
/// on the boundary); such fans are scaled down to this sum, which leaves a
/// gap of π/4 for §4.4's two virtual nodes and keeps the flattened fan from
/// overlapping itself.
pub const MAX_BOUNDARY_FAN: f64 = 1.75 * PI;

/// Largest flattened wedge angle of an interior ring. Scaling a sharp cone's
/// angles up to 2π (§4.2) can open one wedge to π or more, which inverts that
/// ring triangle's reference shape p and with it the sign of every Jacobian
/// fitted to it. Such wedges are held at this angle and the others take up
/// the rest of 2π ("water-filling"), so every flattened triangle stays
/// positively oriented; rings that need no capping are scaled exactly as the
/// paper says.
pub const MAX_FLAT_WEDGE: f64 = 0.9 * PI;

/// Intrinsic quantities of every slot, from mollified corner lengths and angles.
#[derive(Debug, Clone)]
pub struct RingGeometry {
    /// |x_j − x_i| per slot.
    pub spoke_length: Vec<f64>,
    /// 3D angle at x_i of ring triangle t (0 where there is no triangle).
    pub wedge_angle: Vec<f64>,
    /// Angle opposite edge (i, j_t) in ring triangle t (at j_{t+1}); NaN if no triangle.
    pub opposite_next: Vec<f64>,
    /// Angle opposite edge (i, j_t) in ring triangle t−1 (at j_{t−1}); NaN if no triangle.
    pub opposite_prev: Vec<f64>,
    /// Angle at x_j between edge (j, i) and edge (j, j_{t+1}) in triangle t; NaN if none.
    pub at_spoke_next: Vec<f64>,
    /// Angle at x_j between edge (j, i) and edge (j, j_{t−1}) in triangle t−1; NaN if none.
    pub at_spoke_prev: Vec<f64>,
    /// Corner of x_i in the face of ring triangle t (u8::MAX where none).
    pub corner: Vec<u8>,
}

#[inline]
fn corner_of(face: &[u32; 3], v: u32) -> usize {
    if face[0] == v {
        0
    } else if face[1] == v {
        1
    } else {
        2
    }
}

impl RingGeometry {
    /// `lengths` and `angles` are F×3 corner-indexed (see [`crate::mesh::geometry`]).
    pub fn new(topo: &Topology, faces: &[[u32; 3]], lengths: &[[f64; 3]], angles: &[[f64; 3]]) -> RingGeometry {
        let n = topo.ring_vertices.len();
        let mut g = RingGeometry {
            spoke_length: vec![0.0; n],
            wedge_angle: vec![0.0; n],
            opposite_next: vec![f64::NAN; n],
            opposite_prev: vec![f64::NAN; n],
            at_spoke_next: vec![f64::NAN; n],
            at_spoke_prev: vec![f64::NAN; n],
            corner: vec![u8::MAX; n],
        };
        for i in 0..topo.vertex_count {
            let (a, b) = (topo.ring_offsets[i] as usize, topo.ring_offsets[i + 1] as usize);
            let d = b - a;
            for t in 0..d {
                let s = a + t;
                let f = topo.ring_faces[s];
                if f != NO_FACE {
                    let f = f as usize;
                    let c = corner_of(&faces[f], i as u32);
                    g.corner[s] = c as u8;
                    g.wedge_angle[s] = angles[f][c];
                    g.opposite_next[s] = angles[f][(c + 2) % 3];
                    g.at_spoke_next[s] = angles[f][(c + 1) % 3];
                    g.spoke_length[s] = lengths[f][(c + 2) % 3];
                }
                // Triangle t−1 (cyclic for interior rings, absent for t = 0 on a boundary).
                let prev = if t > 0 { s - 1 } else { b - 1 };
                let fp = topo.ring_faces[prev];
                if fp != NO_FACE {
                    let fp = fp as usize;
                    let c = corner_of(&faces[fp], i as u32);
                    g.opposite_prev[s] = angles[fp][(c + 1) % 3];
                    g.at_spoke_prev[s] = angles[fp][(c + 2) % 3];
                    g.spoke_length[s] = lengths[fp][(c + 1) % 3];
                }
            }
        }
        g
    }
}

/// The local flattening of every 1-ring by the discrete exponential map
/// (§4.2): p_i = 0, ‖p_j − p_i‖ = ‖x_j − x_i‖, and ring angles scaled to sum
/// to 2π for interior vertices. Boundary rings keep their 3D angles (§4.4),
/// scaled down only above [`MAX_BOUNDARY_FAN`]. Spoke 0 lies on the +x axis;
/// rings are counter-clockwise. Returns p_j per slot.
pub fn local_flattening(topo: &Topology, geom: &RingGeometry) -> Vec<[f64; 2]> {
    let mut p = vec![[0.0; 2]; topo.ring_vertices.len()];
    let mut wedge = Vec::new();
    for i in 0..topo.vertex_count {
        let (a, b) = (topo.ring_offsets[i] as usize, topo.ring_offsets[i + 1] as usize);
        wedge.clear();
        wedge.extend_from_slice(&geom.wedge_angle[a..b]);
        let sum: f64 = wedge.iter().sum();
        if topo.is_boundary[i] {
            if sum > MAX_BOUNDARY_FAN {
                wedge.iter_mut().for_each(|w| *w *= MAX_BOUNDARY_FAN / sum);
            }
        } else if sum > 0.0 {
            scale_to_full_turn(&mut wedge);
        }
        let mut phi = 0.0f64;
        for (s, w) in (a..b).zip(&wedge) {
            let r = geom.spoke_length[s];
            p[s] = [r * phi.cos(), r * phi.sin()];
            phi += w;
        }
    }
    p
}

/// Scales wedge angles to sum to 2π, none above [`MAX_FLAT_WEDGE`].
fn scale_to_full_turn(wedge: &mut [f64]) {
    let mut capped = vec![false; wedge.len()];
    loop {
        let fixed: f64 = capped.iter().filter(|&&c| c).count() as f64 * MAX_FLAT_WEDGE;
        let rest: f64 = wedge.iter().zip(&capped).filter(|(_, &c)| !c).map(|(w, _)| w).sum();
        if rest <= 0.0 {
            return;
        }
        let scale = (2.0 * PI - fixed) / rest;
        let mut changed = false;
        for (w, c) in wedge.iter().zip(capped.iter_mut()) {
            if !*c && w * scale > MAX_FLAT_WEDGE {
                *c = true;
                changed = true;
            }
        }
        if !changed {
            for (w, &c) in wedge.iter_mut().zip(&capped) {
                *w = if c { MAX_FLAT_WEDGE } else { *w * scale };
            }
            return;
        }
    }
}

// ARAP's and LSCM's flattening: each triangle on its own, not the 1-ring.

/// A flattened triangle whose doubled area is below this fraction of its
/// summed squared edge lengths is degenerate: its angles (and cotangents)
/// are numerically meaningless. After mollification this only happens to a
/// face whose corners all coincide; the guard keeps even that finite.
pub const DEGENERATE_AREA_RATIO: f64 = 1e-10;

/// Each triangle flattened isometrically to the plane (Liu et al. 2008, §3):
/// corner 0 at the origin, corner 1 on the positive x axis, corner 2 above
/// it. `positions` V×3, `faces` F×3; returns F×3×2.
///
/// Built from the edge lengths after the intrinsic mollification of
/// [`crate::mesh::geometry::mollify`] — the same lengths ARAP++ flattens its
/// 1-rings from — so a zero-area face becomes a thin but proper triangle
/// and its angles and cotangents stay finite.
pub fn triangle_flattening(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[[f64; 2]; 3]> {
    let mut lengths = corner_lengths(positions, faces);
    mollify(&mut lengths);
    lengths
        .iter()
        .map(|l| {
            // l[c] is opposite corner c: |x0 x1| = l[2], |x0 x2| = l[1], |x1 x2| = l[0].
            if l[2] == 0.0 {
                return [[0.0, 0.0], [0.0, 0.0], [l[1], 0.0]];
            }
            let x = (l[2] * l[2] + l[1] * l[1] - l[0] * l[0]) / (2.0 * l[2]);
            let y = (l[1] * l[1] - x * x).max(0.0).sqrt();
            [[0.0, 0.0], [l[2], 0.0], [x, y]]
        })
        .collect()
}

/// True for a flattened triangle (3×2) with (numerically) zero area; see
/// [`DEGENERATE_AREA_RATIO`].
pub fn is_degenerate_triangle(z: &[[f64; 2]; 3]) -> bool {
    let e = |i: usize, j: usize| [z[j][0] - z[i][0], z[j][1] - z[i][1]];
    let (e01, e02, e12) = (e(0, 1), e(0, 2), e(1, 2));
    let double_area = e01[0] * e02[1] - e01[1] * e02[0];
    let dot2 = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let scale = dot2(e01, e01) + dot2(e02, e02) + dot2(e12, e12);
    !(double_area > DEGENERATE_AREA_RATIO * scale)
}
