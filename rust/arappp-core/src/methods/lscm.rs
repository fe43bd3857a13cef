//! LSCM, least squares conformal maps (Lévy, Petitjean, Ray and Maillot,
//! SIGGRAPH 2002): free boundary, two pinned vertices.
//!
//! A public method of its own: the initial map of the multi-boundary
//! approach 1 of §4.5 ([`crate::strategies::holes::Holes::LscmInit`]) and a baseline of
//! the paper's Table 3. It needs no hole filling, so it runs on any
//! genus-0 mesh with one or several boundary loops.
//!
//! # The system
//! Every triangle `t` is flattened isometrically
//! ([`crate::local::flatten::triangle_flattening`]) to `z_0, z_1, z_2` (complex numbers)
//! and gives one complex residual (Lévy et al. 2002, §3.3)
//!
//! ```text
//!     r_t = Σ_j W_j U_j / sqrt(2 A_t),   W_j = z_{j+2} − z_{j+1},   U_j = u_j + i v_j,
//! ```
//!
//! which vanishes iff the map of `t` is a similarity (orientation kept). The
//! conformal energy is `E = Σ_t |r_t|²`. Two vertices are pinned, the other
//! UVs minimise `E`.
//!
//! # Why the normal equations
//! The least-squares system `A x = b` (2F × 2(V−2)) is solved through its
//! normal equations `AᵀA x = Aᵀb`, assembled triangle by triangle (6×6 local
//! blocks) and factored once with faer's sparse Cholesky. With two pins
//! `AᵀA` is symmetric positive definite on a connected mesh of proper
//! triangles (Lévy et al. 2002 show the pinned system has full rank), it has the sparsity of the mesh's vertex graph, and the
//! squared condition number of LSCM's well-posed problem is harmless in
//! double precision. A sparse QR of `A` would cost more for no visible gain.
//!
//! Zero-area (degenerate) triangles have no conformal structure and would
//! divide by zero; they contribute instead a weak spring `ε Σ_e |U_a − U_b|²`
//! ([`DEGENERATE_SPRING`]), which keeps the system positive definite even
//! when every face around a vertex is degenerate, and never yields NaN.

use std::time::Instant;

use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;

use crate::error::MeshError;
use crate::local::flatten::{is_degenerate_triangle, triangle_flattening};
use crate::mesh::topology::{check_positions, Topology};
use crate::methods::run::Timings;
use glam::DVec3;

/// Weight of the springs that replace the conformal residual of a
/// degenerate triangle (dimensionless, like the residual's 6×6 block of a
/// well-shaped triangle, whose entries are O(1)).
pub const DEGENERATE_SPRING: f64 = 1e-6;

/// Above this many boundary vertices the farthest pair is found by a double
/// sweep (a 2-approximation that is exact on convex outlines) instead of
/// all pairs.
const EXACT_DIAMETER_LIMIT: usize = 3000;

/// Result of [`lscm`] or [`Lscm::solve`].
#[derive(Debug, Clone)]
pub struct LscmResult {
    /// UV of every vertex (V×2).
    pub uv: Vec<[f64; 2]>,
    /// The two pinned vertices and their UVs.
    pub pins: [(u32, [f64; 2]); 2],
    /// Conformal energy `Σ_t |r_t|²` of the map (0 for a similarity).
    pub energy: f64,
    /// `setup` (flattening, assembly), `factorization`, `solve`, `total`; `local` is 0.
    pub timings: Timings,
}

/// Precomputed LSCM problem: the Cholesky factor of `AᵀA` over the free
/// vertices, kept so that [`Lscm::solve`] can move the pins cheaply.
pub struct Lscm {
    vertex_count: usize,
    pin_vertices: [u32; 2],
    /// Default pin UVs (chosen in [`Lscm::new`]).
    pin_uv: [[f64; 2]; 2],
    /// Free index of every vertex (`u32::MAX` for a pin); dofs `2k` (u), `2k+1` (v).
    free_index: Vec<u32>,
    /// `(free dof, pin k, pin component c, K[dof][pin dof])`: what pin UVs move to the right-hand side.
    pin_coupling: Vec<(u32, u8, u8, f64)>,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    /// Per-face real rows of the residual: `rows[t][r][6]`, columns `u_a u_b u_c v_a v_b v_c`.
    rows: Vec<[[f64; 6]; 2]>,
    faces: Vec<[u32; 3]>,
    setup_seconds: f64,
    factor_seconds: f64,
}

impl Lscm {
    /// Validates the mesh (genus 0, one or more boundary loops, one
    /// component), chooses the pins, assembles and factors `AᵀA`.
    ///
    /// * `positions` — V×3, `faces` — F×3 counter-clockwise.
    /// * `pins` — two distinct vertices with their UVs; `None` picks the two
    ///   boundary vertices farthest apart ([`lscm_pins`]) and places them at
    ///   `(0, 0)` and `(d, 0)`, `d` their 3D distance, so the map has about
    ///   the scale of the surface.
    pub fn new(positions: &[[f64; 3]], faces: &[[u32; 3]], pins: Option<[(u32, [f64; 2]); 2]>) -> Result<Lscm, MeshError> {
        let start = Instant::now();
        check_positions(positions)?;
        let topology = Topology::new(positions.len(), faces)?;
        topology.require_genus_zero_with_boundary()?;
        let pins = match pins {
            Some(p) => {
                for (index, &(vertex, uv)) in p.iter().enumerate() {
                    if vertex as usize >= positions.len() || !uv.iter().all(|c| c.is_finite()) {
                        let reason = "the vertex is out of range or the UV is not finite".to_string();
                        return Err(MeshError::InvalidPin { index, vertex, uv, reason });
                    }
                }
                let (vertex, uv) = p[1];
                if p[0].0 == vertex {
                    let reason = "LSCM needs two distinct pinned vertices, and pin 0 is on the same one".to_string();
                    return Err(MeshError::InvalidPin { index: 1, vertex, uv, reason });
                }
                if p[0].1 == uv {
                    let reason = format!("pin 0 (vertex {}) has the same UV; the map would collapse", p[0].0);
                    return Err(MeshError::InvalidPin { index: 1, vertex, uv, reason });
                }
                p
            }
            None => {
                let [a, b] = lscm_pins(positions, &topology);
                let d = distance(positions[a as usize], positions[b as usize]);
                [(a, [0.0, 0.0]), (b, [d, 0.0])]
            }
        };
        Self::assemble(positions, faces, pins, start)
    }

    fn assemble(positions: &[[f64; 3]], faces: &[[u32; 3]], pins: [(u32, [f64; 2]); 2], start: Instant) -> Result<Lscm, MeshError> {
        let n = positions.len();
        let pin_vertices = [pins[0].0, pins[1].0];
        let mut free_index = vec![u32::MAX; n];
        let mut k = 0u32;
        for (v, slot) in free_index.iter_mut().enumerate() {
            if !pin_vertices.contains(&(v as u32)) {
                *slot = k;
                k += 1;
            }
        }
        let free = k as usize;
        let dof = |v: u32, c: usize| -> Dof {
            match free_index[v as usize] {
                u32::MAX => Dof::Pin(if v == pin_vertices[0] { 0 } else { 1 }, c as u8),
                f => Dof::Free(2 * f + c as u32),
            }
        };

        let flat = triangle_flattening(positions, faces);
        let rows: Vec<[[f64; 6]; 2]> = flat.iter().map(conformal_residual_rows).collect();

        let mut triplets: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(faces.len() * 21);
        let mut pin_coupling = Vec::new();
        for (t, face) in faces.iter().enumerate() {
            let block = residual_normal_block(&rows[t], &flat[t]);
            // Column layout of `block`: u_a u_b u_c v_a v_b v_c.
            let dofs: [Dof; 6] = [dof(face[0], 0), dof(face[1], 0), dof(face[2], 0), dof(face[0], 1), dof(face[1], 1), dof(face[2], 1)];
            for r in 0..6 {
                let Dof::Free(row) = dofs[r] else { continue };
                for c in 0..6 {
                    let value = block[r][c];
                    if value == 0.0 {
                        continue;
                    }
                    match dofs[c] {
                        // Cholesky reads the lower triangle only.
                        Dof::Free(col) if col <= row => triplets.push(Triplet::new(row as usize, col as usize, value)),
                        Dof::Free(_) => {}
                        Dof::Pin(p, comp) => pin_coupling.push((row, p, comp, value)),
                    }
                }
            }
        }
        let setup_seconds = start.elapsed().as_secs_f64();

        let factor_start = Instant::now();
        crate::global::factor::sequential_faer();
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(2 * free, 2 * free, &triplets)
            .map_err(|e| MeshError::Factorization(format!("LSCM matrix assembly: {e:?}")))?;
        let llt =
            matrix.sp_cholesky(Side::Lower).map_err(|e| MeshError::Factorization(format!("LSCM normal equations (Cholesky): {e:?}")))?;
        let factor_seconds = factor_start.elapsed().as_secs_f64();

        Ok(Lscm {
            vertex_count: n,
            pin_vertices,
            pin_uv: [pins[0].1, pins[1].1],
            free_index,
            pin_coupling,
            llt,
            rows,
            faces: faces.to_vec(),
            setup_seconds,
            factor_seconds,
        })
    }

    /// The pinned vertices.
    pub fn pin_vertices(&self) -> [u32; 2] {
        self.pin_vertices
    }

    /// Solves for the UVs with the pins at `pin_uv` (`None`: the UVs given
    /// to or chosen by [`Lscm::new`]). Reuses the factorization.
    pub fn solve(&self, pin_uv: Option<[[f64; 2]; 2]>) -> Result<LscmResult, MeshError> {
        let start = Instant::now();
        let pin_uv = pin_uv.unwrap_or(self.pin_uv);
        let free = (self.vertex_count - 2) * 2;
        let mut rhs = Mat::<f64>::zeros(free, 1);
        for &(row, p, c, value) in &self.pin_coupling {
            rhs[(row as usize, 0)] -= value * pin_uv[p as usize][c as usize];
        }
        self.llt.solve_in_place(&mut rhs);

        let mut uv = vec![[0.0; 2]; self.vertex_count];
        for (v, uv_v) in uv.iter_mut().enumerate() {
            match self.free_index[v] {
                u32::MAX => *uv_v = pin_uv[if v as u32 == self.pin_vertices[0] { 0 } else { 1 }],
                k => *uv_v = [rhs[(2 * k as usize, 0)], rhs[(2 * k as usize + 1, 0)]],
            }
            if !(uv_v[0].is_finite() && uv_v[1].is_finite()) {
                return Err(MeshError::NonFiniteResult { vertex: v as u32 });
            }
        }
        let energy = conformal_energy(&self.rows, &self.faces, &uv);
        let solve = start.elapsed().as_secs_f64();
        Ok(LscmResult {
            uv,
            pins: [(self.pin_vertices[0], pin_uv[0]), (self.pin_vertices[1], pin_uv[1])],
            energy,
            timings: Timings {
                setup: self.setup_seconds,
                factorization: self.factor_seconds,
                local: 0.0,
                solve,
                total: self.setup_seconds + self.factor_seconds + solve,
                ..Timings::default()
            },
        })
    }
}

/// One-shot LSCM: [`Lscm::new`] then [`Lscm::solve`]. Per-vertex UVs (V×2).
pub fn lscm(positions: &[[f64; 3]], faces: &[[u32; 3]], pins: Option<[(u32, [f64; 2]); 2]>) -> Result<LscmResult, MeshError> {
    Lscm::new(positions, faces, pins)?.solve(None)
}

/// The two boundary vertices farthest apart in 3D, over all boundary loops:
/// LSCM's automatic pins (pinning far apart keeps the map well conditioned).
/// Exact up to [`EXACT_DIAMETER_LIMIT`] boundary vertices, a double sweep above.
pub fn lscm_pins(positions: &[[f64; 3]], topology: &Topology) -> [u32; 2] {
    let boundary: Vec<u32> = topology.boundary_loops.iter().flatten().copied().collect();
    let d2 = |a: u32, b: u32| distance_squared(positions[a as usize], positions[b as usize]);
    if boundary.len() < 2 {
        // Unreachable for a validated mesh with a boundary; keep a valid answer anyway.
        return [0, (topology.vertex_count.min(2) - 1) as u32];
    }
    if boundary.len() <= EXACT_DIAMETER_LIMIT {
        let mut best = (0.0, boundary[0], boundary[1]);
        for (i, &a) in boundary.iter().enumerate() {
            for &b in &boundary[i + 1..] {
                let d = d2(a, b);
                if d > best.0 {
                    best = (d, a, b);
                }
            }
        }
        return [best.1, best.2];
    }
    let farthest = |from: u32| *boundary.iter().max_by(|&&x, &&y| d2(from, x).total_cmp(&d2(from, y))).unwrap();
    let a = farthest(boundary[0]);
    let b = farthest(a);
    [a, b]
}

/// Conformal energy `Σ_t |r_t|²` of per-vertex UVs (V×2); the residual rows
/// already carry `1/sqrt(2A_t)`. Degenerate triangles (zero rows) add nothing.
fn conformal_energy(rows: &[[[f64; 6]; 2]], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> f64 {
    faces
        .iter()
        .zip(rows)
        .map(|(f, r)| {
            let x = [
                uv[f[0] as usize][0],
                uv[f[1] as usize][0],
                uv[f[2] as usize][0],
                uv[f[0] as usize][1],
                uv[f[1] as usize][1],
                uv[f[2] as usize][1],
            ];
            let re: f64 = (0..6).map(|c| r[0][c] * x[c]).sum();
            let im: f64 = (0..6).map(|c| r[1][c] * x[c]).sum();
            re * re + im * im
        })
        .sum()
}

#[derive(Clone, Copy)]
enum Dof {
    Free(u32),
    /// Pin index (0 or 1) and component (0 = u, 1 = v).
    Pin(u8, u8),
}

/// The two real rows (real and imaginary part) of the conformal residual
/// `r_t` of one flattened triangle `z` (3×2); columns `u_0 u_1 u_2 v_0 v_1 v_2`.
/// A degenerate triangle gives zero rows (see [`residual_normal_block`]).
fn conformal_residual_rows(z: &[[f64; 2]; 3]) -> [[f64; 6]; 2] {
    if is_degenerate_triangle(z) {
        return [[0.0; 6]; 2];
    }
    let double_area = (z[1][0] - z[0][0]) * (z[2][1] - z[0][1]) - (z[2][0] - z[0][0]) * (z[1][1] - z[0][1]);
    let s = 1.0 / double_area.sqrt();
    let mut rows = [[0.0; 6]; 2];
    for j in 0..3 {
        // W_j = z_{j+2} − z_{j+1} = a + i b;  W_j U_j = (a u − b v) + i (b u + a v).
        let a = z[(j + 2) % 3][0] - z[(j + 1) % 3][0];
        let b = z[(j + 2) % 3][1] - z[(j + 1) % 3][1];
        rows[0][j] = a * s;
        rows[0][3 + j] = -b * s;
        rows[1][j] = b * s;
        rows[1][3 + j] = a * s;
    }
    rows
}

/// The 6×6 block `MᵀM` of one triangle's rows, or for a degenerate triangle
/// the springs `DEGENERATE_SPRING · Σ_e |U_a − U_b|²` (u and v alike).
fn residual_normal_block(rows: &[[f64; 6]; 2], z: &[[f64; 2]; 3]) -> [[f64; 6]; 6] {
    let mut k = [[0.0; 6]; 6];
    if is_degenerate_triangle(z) {
        for comp in 0..2 {
            for e in 0..3 {
                let (a, b) = (3 * comp + e, 3 * comp + (e + 1) % 3);
                k[a][a] += DEGENERATE_SPRING;
                k[b][b] += DEGENERATE_SPRING;
                k[a][b] -= DEGENERATE_SPRING;
                k[b][a] -= DEGENERATE_SPRING;
            }
        }
        return k;
    }
    for (r, kr) in k.iter_mut().enumerate() {
        for (c, krc) in kr.iter_mut().enumerate() {
            *krc = rows[0][r] * rows[0][c] + rows[1][r] * rows[1][c];
        }
    }
    k
}

fn distance_squared(a: [f64; 3], b: [f64; 3]) -> f64 {
    DVec3::from_array(a).distance_squared(DVec3::from_array(b))
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    DVec3::from_array(a).distance(DVec3::from_array(b))
}
