//! ARAP parameterization (Liu, Zhang, Xu, Gotsman and Gortler, *A local/global
//! approach to mesh parameterization*, SGP 2008) as the special case of §4.2.
//!
//! §4.2 of the ARAP++ paper: with the Dirichlet weights of Eq. (3) split by
//! side of the edge, `ω⁽¹⁾_ij = cot ∠(x_i, x_{j+1}, x_j)` and
//! `ω⁽²⁾_ij = cot ∠(x_i, x_{j−1}, x_j)` (the equations after Eq. (5)), and
//! with every triangle flattened on its own instead of the 1-ring, the local
//! energy E(f_i) of Eq. (5) is ARAP's. This module is that mode:
//!
//! * local flattening: each triangle isometrically to the plane ([`triangle_flattening`]);
//! * local phase: per triangle the rotation closest to its Jacobian
//!   ([`closest_rotation`], the SVD fit of §4.2 with the sign fix for reflections);
//! * global phase: the symmetric cotan Laplacian, one vertex fixed, factored
//!   once (sparse Cholesky) — the exact minimiser of the energy for fixed
//!   rotations, so the energy cannot rise from one iteration to the next.
//!
//! # Energy convention
//! [`arap_energy`] is W = Σ_i E(f_i) of §4.3 with E(f_i) of Eq. (5) in this
//! special case (the paper's ½ of averaging the two orientations). Every
//! (triangle, edge) term appears in two E(f_i), so
//! `W = Σ_t Σ_e cot θ_t^e ‖Δu − L_t Δx‖² = 2 · E_Liu`, where Liu et al.'s
//! energy `E_Liu = ½ Σ_t Σ_e cot θ_t^e ‖…‖²` carries its own ½ and equals
//! `Σ_t A_t ‖J_t − L_t‖²_F`. The test `lscm_arap.rs` checks `W = 2 E_Liu`.
//!
//! Only one vertex is fixed: the rotations are fitted, so the energy is
//! invariant under translation alone, and the fixed vertex only removes that
//! freedom — the result does not depend on which vertex it is (up to a
//! translation).

use std::time::Instant;

use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

use crate::analysis::metrics::distortion_per_vertex;
use crate::error::MeshError;
use crate::local::flatten::{is_degenerate_triangle, triangle_flattening};
use crate::local::flatten::{local_flattening, RingGeometry};
use crate::local::weights::ring_weights;
use crate::local::weights::Weights;
use crate::mesh::geometry::{corner_angles, corner_lengths, dot2, mollify, sub2, triangle_area};
use crate::mesh::topology::{check_positions, Topology, NO_FACE};
use crate::methods::init::initial_map;
use crate::methods::lscm::{lscm, DEGENERATE_SPRING};
use crate::methods::run::{DiskResult, IterationRecord, Timings};
use crate::methods::solver::SolverOptions;
use glam::{DMat2, DVec2};

/// Cotangent weights of every flattened triangle (F×3): entry `i` is the
/// cotangent of the angle at corner `i+2`, opposite the edge `(i, i+1)` —
/// ω⁽¹⁾ / ω⁽²⁾ of §4.2 for that edge, seen from its two end points.
///
/// A degenerate triangle gets `DEGENERATE_SPRING` on all three edges: its
/// true cotangents are infinite, and clamping them separately would make
/// the triangle's block indefinite (cot a cot b + cot b cot c + cot c cot a
/// must stay 1 ≥ 0), while three small positive springs keep it positive
/// semi-definite and the Laplacian positive definite after fixing a vertex.
pub fn triangle_cotangents(flat: &[[[f64; 2]; 3]]) -> Vec<[f64; 3]> {
    flat.iter()
        .map(|z| {
            if is_degenerate_triangle(z) {
                return [DEGENERATE_SPRING; 3];
            }
            let double_area = (z[1][0] - z[0][0]) * (z[2][1] - z[0][1]) - (z[2][0] - z[0][0]) * (z[1][1] - z[0][1]);
            let mut cot = [0.0; 3];
            for (i, c) in cot.iter_mut().enumerate() {
                let k = (i + 2) % 3;
                let a = [z[i][0] - z[k][0], z[i][1] - z[k][1]];
                let b = [z[(i + 1) % 3][0] - z[k][0], z[(i + 1) % 3][1] - z[k][1]];
                *c = dot2(a, b) / double_area;
            }
            cot
        })
        .collect()
}

/// The rotation closest (Frobenius) to a 2×2 matrix `m` (row-major):
/// `R(φ)` with `φ = atan2(m₁₀ − m₀₁, m₀₀ + m₁₁)`, which maximises `tr(Rᵀm)`.
/// It equals the SVD fit `U diag(1, det(UVᵀ)) Vᵀ` of §4.2 (Conclusion 3,
/// δ1 = δ2 = 1) with ARAP's sign fix for reflections, without an SVD.
/// `m = 0` gives the identity.
pub fn closest_rotation(m: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let phi = (m[1][0] - m[0][1]).atan2(m[0][0] + m[1][1]);
    let (s, c) = phi.sin_cos();
    [[c, -s], [s, c]]
}

/// Local phase of ARAP: per triangle the rotation closest to its Jacobian
/// from the flattened triangle `flat[t]` to the UV triangle. Fitted to Liu's
/// covariance `S_t = Σ_e cot θ_t^e Δu_e Δx_eᵀ`, which is `2 A_t J_t` for a
/// proper triangle (the same rotation) and stays finite for a degenerate
/// one, where `J_t` does not exist. Returns F×2×2.
pub fn arap_rotations(flat: &[[[f64; 2]; 3]], cot: &[[f64; 3]], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> Vec<[[f64; 2]; 2]> {
    faces
        .iter()
        .enumerate()
        .map(|(t, f)| {
            let mut s = [[0.0; 2]; 2];
            for i in 0..3 {
                let j = (i + 1) % 3;
                let du = sub2(uv[f[i] as usize], uv[f[j] as usize]);
                let dx = sub2(flat[t][i], flat[t][j]);
                for r in 0..2 {
                    for c in 0..2 {
                        s[r][c] += cot[t][i] * du[r] * dx[c];
                    }
                }
            }
            closest_rotation(s)
        })
        .collect()
}

/// W = Σ_i E(f_i) (§4.3) with E(f_i) of Eq. (5) in ARAP's special case:
///
/// ```text
/// E(f_i) = Σ_j ½ ( ω⁽¹⁾_ij ‖(q_i − q_j) − L_(i,j,j+1) (p_i − p_j)‖²
///                + ω⁽²⁾_ij ‖(q_i − q_j) − L_(i,j,j−1) (p_i − p_j)‖² ),
/// ```
///
/// `p` the per-triangle flattening of the triangle the L belongs to. Summed
/// over the ordered 1-rings of `topology` (a boundary spoke has one of the
/// two terms), independently of the triangle-wise assembly of the global
/// phase. Equals `2 · E_Liu` (see the module doc).
pub fn arap_energy(
    topology: &Topology,
    faces: &[[u32; 3]],
    flat: &[[[f64; 2]; 3]],
    cot: &[[f64; 3]],
    rotations: &[[[f64; 2]; 2]],
    uv: &[[f64; 2]],
) -> f64 {
    let mut w = 0.0;
    for i in 0..topology.vertex_count {
        for &t in topology.ring_face_ids(i) {
            if t == NO_FACE {
                continue;
            }
            let t = t as usize;
            // Face t = (i, j_s, j_{s+1}) counter-clockwise: i at corner c.
            let c = faces[t].iter().position(|&v| v as usize == i).expect("ring face contains its centre");
            let (c1, c2) = ((c + 1) % 3, (c + 2) % 3);
            // Spoke j_s = corner c1: ω⁽¹⁾, the angle at corner c2 (opposite edge (c, c1)).
            // Spoke j_{s+1} = corner c2: ω⁽²⁾, the angle at corner c1 (opposite edge (c2, c)).
            for (corner, weight) in [(c1, cot[t][c]), (c2, cot[t][c2])] {
                let dq = sub2(uv[i], uv[faces[t][corner] as usize]);
                let dp = sub2(flat[t][c], flat[t][corner]);
                let r = sub2(dq, mat_vec(rotations[t], dp));
                w += 0.5 * weight * dot2(r, r);
            }
        }
    }
    w
}

/// Precomputed ARAP problem: flattened triangles, cotangents, and the
/// Cholesky factor of the cotan Laplacian with one vertex fixed.
pub struct Arap {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    topology: Topology,
    flat: Vec<[[f64; 2]; 3]>,
    cot: Vec<[f64; 3]>,
    fixed_vertex: u32,
    /// Free index of every vertex, `u32::MAX` for the fixed one.
    free_index: Vec<u32>,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    options: SolverOptions,
    setup_seconds: f64,
    factor_seconds: f64,
}

impl Arap {
    /// Validates the mesh (genus 0 with one or more boundary loops: ARAP
    /// needs no hole filling), flattens the triangles and factors the
    /// global matrix.
    ///
    /// Uses `options.max_iterations`, `options.tolerance` (§4.3 stopping
    /// rule) and `options.fixed_vertex` (`None`: vertex 0 — any vertex gives
    /// the same map up to translation). Weights, fitting and global system are
    /// those of ARAP by definition; the other options do not apply.
    pub fn new(positions: &[[f64; 3]], faces: &[[u32; 3]], options: &impl AsRef<SolverOptions>) -> Result<Arap, MeshError> {
        let options = options.as_ref();
        let start = Instant::now();
        options.validate()?;
        check_positions(positions)?;
        let topology = Topology::new(positions.len(), faces)?;
        topology.require_genus_zero_with_boundary()?;
        let n = positions.len();
        let fixed_vertex = match options.fixed_vertex {
            Some(v) if (v as usize) < n => v,
            Some(v) => return Err(MeshError::InvalidFixedVertex { vertex: v }),
            None => 0,
        };
        let flat = triangle_flattening(positions, faces);
        let cot = triangle_cotangents(&flat);

        let mut free_index = vec![u32::MAX; n];
        let mut k = 0u32;
        for (v, slot) in free_index.iter_mut().enumerate() {
            if v as u32 != fixed_vertex {
                *slot = k;
                k += 1;
            }
        }
        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(faces.len() * 9);
        for (t, f) in faces.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (free_index[f[i] as usize], free_index[f[(i + 1) % 3] as usize]);
                let w = cot[t][i];
                for (r, c, val) in [(a, a, w), (b, b, w), (a.max(b), a.min(b), -w)] {
                    // Only the lower triangle is read; rows/columns of the fixed vertex are dropped.
                    if r != u32::MAX && c != u32::MAX {
                        triplets.push(Triplet::new(r as usize, c as usize, val));
                    }
                }
            }
        }
        let setup_seconds = start.elapsed().as_secs_f64();
        let factor_start = Instant::now();
        let free = n - 1;
        crate::global::factor::sequential_faer();
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(free, free, &triplets)
            .map_err(|e| MeshError::Factorization(format!("ARAP Laplacian assembly: {e:?}")))?;
        let llt =
            matrix.sp_cholesky(Side::Lower).map_err(|e| MeshError::Factorization(format!("ARAP cotan Laplacian (Cholesky): {e:?}")))?;
        let factor_seconds = factor_start.elapsed().as_secs_f64();
        Ok(Arap {
            positions: positions.to_vec(),
            faces: faces.to_vec(),
            topology,
            flat,
            cot,
            fixed_vertex,
            free_index,
            llt,
            options: options.clone(),
            setup_seconds,
            factor_seconds,
        })
    }

    /// The per-triangle flattening (F×3×2).
    pub fn flattening(&self) -> &[[[f64; 2]; 3]] {
        &self.flat
    }

    /// The cotangent weights (F×3), see [`triangle_cotangents`].
    pub fn cotangents(&self) -> &[[f64; 3]] {
        &self.cot
    }

    /// W of `uv` (V×2) with the rotations fitted to it ([`arap_energy`]).
    pub fn energy(&self, uv: &[[f64; 2]]) -> f64 {
        let rotations = arap_rotations(&self.flat, &self.cot, &self.faces, uv);
        arap_energy(&self.topology, &self.faces, &self.flat, &self.cot, &rotations, uv)
    }

    /// Runs ARAP from [`arap_start`] (LSCM unless it folds), as libigl and
    /// CGAL start it. [`Arap::solve_from`] with [`arap_initial_map`] is the
    /// paper's Table 2 setting instead, the start ARAP++ has.
    pub fn solve(&self) -> Result<DiskResult, MeshError> {
        let start = Instant::now();
        let initial = arap_start(&self.positions, &self.faces)?;
        let init_seconds = start.elapsed().as_secs_f64();
        let mut result = self.solve_from(&initial)?;
        // The initial map is part of the precomputation, as in Algorithm 1 line 3.
        result.timings.setup += init_seconds;
        result.timings.total += init_seconds;
        Ok(result)
    }

    /// Runs the local/global loop from `initial_uv` (V×2). History entry 0 is
    /// the initial map, entries 1.. the iterations; each records the metrics
    /// ([`distortion_per_vertex`]) and W with the rotations fitted to that map.
    /// Stops after `max_iterations`, or when angle and area distortion both
    /// change by less than `tolerance` (§4.3).
    pub fn solve_from(&self, initial_uv: &[[f64; 2]]) -> Result<DiskResult, MeshError> {
        let n = self.positions.len();
        if initial_uv.len() != n {
            return Err(MeshError::ShapeMismatch(format!("initial map has {} UVs for {} vertices", initial_uv.len(), n)));
        }
        if let Some(v) = initial_uv.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(MeshError::NonFiniteResult { vertex: v as u32 });
        }
        let mut timings = Timings { setup: self.setup_seconds, factorization: self.factor_seconds, ..Timings::default() };
        let mut uv = initial_uv.to_vec();
        let mut rotations = arap_rotations(&self.flat, &self.cot, &self.faces, &uv);
        let mut metrics = distortion_per_vertex(&self.positions, &self.faces, &uv)?;
        let mut history = vec![IterationRecord {
            iteration: 0,
            metrics,
            energy: arap_energy(&self.topology, &self.faces, &self.flat, &self.cot, &rotations, &uv),
        }];
        for iteration in 1..=self.options.max_iterations {
            let solve_start = Instant::now();
            uv = self.global_phase(&rotations, uv[self.fixed_vertex as usize])?;
            timings.solve += solve_start.elapsed().as_secs_f64();

            let local_start = Instant::now();
            rotations = arap_rotations(&self.flat, &self.cot, &self.faces, &uv);
            timings.local += local_start.elapsed().as_secs_f64();

            let previous = metrics;
            metrics = distortion_per_vertex(&self.positions, &self.faces, &uv)?;
            history.push(IterationRecord {
                iteration,
                metrics,
                energy: arap_energy(&self.topology, &self.faces, &self.flat, &self.cot, &rotations, &uv),
            });
            if (metrics.angle - previous.angle).abs() < self.options.tolerance
                && (metrics.area - previous.area).abs() < self.options.tolerance
            {
                break;
            }
        }
        timings.total = timings.setup + timings.factorization + timings.local + timings.solve;
        Ok(DiskResult { uv, metrics, history, fixed_vertex: self.fixed_vertex, restarts: 0, timings })
    }

    /// Global phase: `Σ_j w_ij (u_i − u_j) = Σ_{t ∋ ij} cot θ_t^{ij} L_t (x_i − x_j)`,
    /// `w_ij = cot α_ij + cot β_ij`, with the fixed vertex at `fixed_uv`.
    fn global_phase(&self, rotations: &[[[f64; 2]; 2]], fixed_uv: [f64; 2]) -> Result<Vec<[f64; 2]>, MeshError> {
        let n = self.positions.len();
        let mut rhs = Mat::<f64>::zeros(n - 1, 2);
        for (t, f) in self.faces.iter().enumerate() {
            for i in 0..3 {
                let j = (i + 1) % 3;
                let w = self.cot[t][i];
                let d = mat_vec(rotations[t], sub2(self.flat[t][i], self.flat[t][j]));
                let (a, b) = (self.free_index[f[i] as usize], self.free_index[f[j] as usize]);
                for c in 0..2 {
                    // Moving the fixed vertex's known column to the right-hand side adds w·u_fixed.
                    if a != u32::MAX {
                        rhs[(a as usize, c)] += w * d[c] + if b == u32::MAX { w * fixed_uv[c] } else { 0.0 };
                    }
                    if b != u32::MAX {
                        rhs[(b as usize, c)] += -w * d[c] + if a == u32::MAX { w * fixed_uv[c] } else { 0.0 };
                    }
                }
            }
        }
        self.llt.solve_in_place(&mut rhs);
        let mut uv = vec![fixed_uv; n];
        for (v, p) in uv.iter_mut().enumerate() {
            let k = self.free_index[v];
            if k != u32::MAX {
                *p = [rhs[(k as usize, 0)], rhs[(k as usize, 1)]];
            }
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(MeshError::NonFiniteResult { vertex: v as u32 });
            }
        }
        Ok(uv)
    }
}

/// The initial map of ARAP, the one of ARAP++ so the two start from the
/// same map (Table 2). `positions` V×3, `faces` F×3; returns V×2.
///
/// * One boundary loop: Floater's shape-preserving map with the boundary on
///   a circle ([`crate::methods::init::initial_map`], Algorithm 1 line 3), built from
///   the same mollified lengths, flattened 1-rings and weights as
///   [`crate::methods::solver::Solver`] builds it.
/// * Several loops: LSCM with automatic pins ([`lscm`]), the initial map of
///   §4.5 approach 1 — Floater's map would need the holes filled.
pub fn arap_initial_map(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<[f64; 2]>, MeshError> {
    check_positions(positions)?;
    let topology = Topology::new(positions.len(), faces)?;
    topology.require_genus_zero_with_boundary()?;
    if topology.boundary_loops.len() > 1 {
        return Ok(lscm(positions, faces, None)?.uv);
    }
    let mut lengths = corner_lengths(positions, faces);
    mollify(&mut lengths);
    let angles = corner_angles(&lengths);
    let geometry = RingGeometry::new(&topology, faces, &lengths, &angles);
    let rings = local_flattening(&topology, &geometry);
    let weights = ring_weights(Weights::ShapePreserving, &topology, &geometry, &rings);
    let area: f64 = lengths.iter().map(|&l| triangle_area(l)).sum();
    initial_map(&topology, positions, &weights, &topology.boundary_loops[0], area)
}

/// The start of [`Arap::solve`]: LSCM with its automatic pins when it is
/// flip-free and non-degenerate, else [`arap_initial_map`].
///
/// LSCM is a similarity wherever the surface is developable, so on such a
/// surface ARAP starts from a rigid map up to scale and one iteration removes
/// the scale. From Floater's map with the boundary on a circle, a non-convex
/// planar disk is still far from rigid after the default five iterations
/// (local/global converges linearly); LSCM can fold on hard meshes, where
/// Floater's map (a bijection) is the fallback.
pub fn arap_start(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<Vec<[f64; 2]>, MeshError> {
    if let Ok(l) = lscm(positions, faces, None) {
        let m = distortion_per_vertex(positions, faces, &l.uv)?;
        if m.flipped == 0 && m.degenerate == 0 && l.uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()) {
            return Ok(l.uv);
        }
    }
    arap_initial_map(positions, faces)
}

/// One-shot ARAP (Liu et al. 2008): [`Arap::new`] then [`Arap::solve`].
/// Per-vertex UVs (V×2) in the same [`DiskResult`] as ARAP++.
pub fn arap(positions: &[[f64; 3]], faces: &[[u32; 3]], options: &impl AsRef<SolverOptions>) -> Result<DiskResult, MeshError> {
    Arap::new(positions, faces, options)?.solve()
}

/// `m` (rows) times `v`.
fn mat_vec(m: [[f64; 2]; 2], v: [f64; 2]) -> [f64; 2] {
    DMat2::from_cols_array_2d(&m).transpose().mul_vec2(DVec2::from_array(v)).to_array()
}
