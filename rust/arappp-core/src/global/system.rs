//! The global phase (§4.3): the sparse system of Eq. (6) (or the symmetric
//! minimiser of W) with the fixed vertices or pins held, factored once per
//! fixed set, and its solve for u and v together.

use crate::error::MeshError;
use crate::global::factor::{sparse_matrix, Factorization};
use crate::mesh::topology::Topology;
use faer::sparse::Triplet;
use faer::Mat;

/// A pinned vertex and its UV, a hard constraint of the global phase.
pub type Pin = (u32, [f64; 2]);

/// Which linear system the global phase solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GlobalSystem {
    /// Eq. (6) as written: row i comes from E(f_i) alone. Not symmetric for
    /// mean-value weights; sparse LU. The default: it gives equal or lower
    /// area distortion and fewer flips than the symmetric minimiser of W
    /// (docs/DESIGN.md, "Paper readings", and the benchmark example).
    Eq6,
    /// The exact minimiser of W = Σ E(f_i) over q for fixed L: a symmetric
    /// Laplacian with weights ω_ij + ω_ji; sparse Cholesky.
    Symmetric,
    /// [`GlobalSystem::Eq6`] on islands up to [`LARGE_ISLAND_FACES`] faces,
    /// [`GlobalSystem::Symmetric`] above. faer's sparse LU sizes its work by
    /// the George–Ng bound (the Cholesky structure of AᵀA), so on large islands
    /// Eq. (6)'s LU costs several times the Cholesky, while there the two
    /// systems reach nearly the same distortion (measured with `examples/phases`:
    /// docs/notes/2026-12-22-figures-from-code-comments.md).
    Auto,
}

/// Islands with more faces than this take the fast path of the `Auto`
/// options: [`GlobalSystem::Symmetric`] (one Cholesky instead of an LU) and
/// the symmetrised shape-preserving start (one Cholesky instead of an LU and
/// an LSCM). Below it the factorizations are cheap, and the paper's Eq. (6)
/// with the best start is kept.
pub const LARGE_ISLAND_FACES: usize = 100_000;

impl GlobalSystem {
    /// The system an island of `faces` faces solves: `Auto` resolved.
    pub fn resolve(self, faces: usize) -> GlobalSystem {
        match self {
            GlobalSystem::Auto if faces > LARGE_ISLAND_FACES => GlobalSystem::Symmetric,
            GlobalSystem::Auto => GlobalSystem::Eq6,
            s => s,
        }
    }
}

names!(GlobalSystem, "global system",
    "eq6" => GlobalSystem::Eq6,
    "symmetric" => GlobalSystem::Symmetric,
    "auto" => GlobalSystem::Auto);

/// The factored global system for one set of fixed vertices.
pub(crate) struct GlobalPhase {
    pub(crate) fixed: Vec<u32>,
    pub(crate) free: Vec<u32>,
    /// (row, fixed vertex, A[row, fixed]) moved to the right-hand side.
    coupling: Vec<(u32, u32, f64)>,
    factor: Factorization,
    /// Left null vector π of the full Eq. (6) matrix (πᵀT = 0), per vertex,
    /// when one vertex is fixed; see [`GlobalPhase::solve`].
    left_null: Option<Vec<f64>>,
}

impl GlobalPhase {
    /// Factors the global matrix with `fixed` held (§4.3): Eq. (6) rows
    /// q_i − Σ_j ω_ij q_j, or the symmetric minimiser of W.
    pub(crate) fn new(
        topo: &Topology,
        weights: &[f64],
        twin: &[u32],
        system: GlobalSystem,
        fixed: &[u32],
    ) -> Result<GlobalPhase, MeshError> {
        let n = topo.vertex_count;
        let mut index = vec![0u32; n];
        for &f in fixed {
            index[f as usize] = u32::MAX;
        }
        let mut free = Vec::with_capacity(n);
        for i in 0..n {
            if index[i] != u32::MAX {
                index[i] = free.len() as u32;
                free.push(i as u32);
            }
        }
        let mut triplets = Vec::with_capacity(topo.ring_vertices.len() + n);
        let mut coupling = Vec::new();
        for (r, &i) in free.iter().enumerate() {
            let (a, b) = (topo.ring_offsets[i as usize] as usize, topo.ring_offsets[i as usize + 1] as usize);
            let mut diag = 0.0;
            for s in a..b {
                let j = topo.ring_vertices[s];
                let w = match system {
                    GlobalSystem::Eq6 => weights[s],
                    // (Auto is resolved in Solver::with_pins before it gets here.)
                    GlobalSystem::Symmetric | GlobalSystem::Auto => weights[s] + weights[twin[s] as usize],
                };
                diag += w;
                if index[j as usize] == u32::MAX {
                    coupling.push((r as u32, j, -w));
                } else {
                    triplets.push(Triplet::new(r, index[j as usize] as usize, -w));
                }
            }
            triplets.push(Triplet::new(r, r, diag));
        }
        // Assembled, the triplets go before the factorization's fill is allocated.
        let matrix = sparse_matrix(free.len(), &triplets)?;
        drop(triplets);
        let mut factor = match system {
            GlobalSystem::Eq6 => Factorization::lu_of(&matrix)?,
            // Negative cotan weights can make the symmetric matrix indefinite: fall back to LU.
            GlobalSystem::Symmetric | GlobalSystem::Auto => {
                Factorization::cholesky_of(&matrix).or_else(|_| Factorization::lu_of(&matrix))?
            }
        };
        drop(matrix);
        // πᵀT = 0 with π_f = 1: for the free columns, Aᵀπ' = −(row f of T), one transposed solve.
        let left_null = if fixed.len() == 1 && system == GlobalSystem::Eq6 {
            let f = fixed[0] as usize;
            let mut y = Mat::<f64>::zeros(free.len(), 1);
            let (a, b) = (topo.ring_offsets[f] as usize, topo.ring_offsets[f + 1] as usize);
            for s in a..b {
                let j = topo.ring_vertices[s] as usize;
                let r = free.binary_search(&(j as u32)).expect("a neighbour of the fixed vertex is free");
                y[(r, 0)] += weights[s];
            }
            factor.solve_transpose_in_place(y.as_mut());
            let mut pi = vec![0.0; n];
            pi[f] = 1.0;
            for (r, &i) in free.iter().enumerate() {
                pi[i as usize] = y[(r, 0)];
            }
            pi.iter().all(|x| x.is_finite()).then_some(pi)
        } else {
            None
        };
        Ok(GlobalPhase { fixed: fixed.to_vec(), free, coupling, factor, left_null })
    }

    /// The global phase (§4.3): solves Eq. (6) (or Eq. (7) when `row_scale`,
    /// holding μ_i^θ, is given) for u and v at once with the kept factorization.
    ///
    /// With one fixed vertex, the n×n matrix T of Eq. (6) is singular
    /// (T·1 = 0) and, not being symmetric, its left null vector π is not 1:
    /// T q = b is solvable only when πᵀb = 0, which Eq. (6)'s b is not. Simply
    /// dropping the fixed vertex's row dumps the whole inconsistency
    /// (πᵀb/π_f) on that one vertex — the overlap around the fixed point that
    /// §4.3 / Fig. 5 post-processes. Subtracting the constant (πᵀb/πᵀ1) from
    /// every row first makes the system consistent, so the fixed vertex only
    /// removes the translation. (The symmetric system has π = 1 and Σb = 0.)
    pub(crate) fn solve(
        &mut self,
        rhs: &mut [[f64; 2]],
        q: &mut [[f64; 2]],
        fixed_uv: &[[f64; 2]],
        row_scale: Option<&[f64]>,
        x: &mut Mat<f64>,
    ) {
        if let Some(mu) = row_scale {
            // Eq. (7): μ_i^θ multiplies row i's left-hand side; dividing the
            // right-hand side instead keeps the factored matrix unchanged.
            for (b, m) in rhs.iter_mut().zip(mu) {
                *b = [b[0] / m, b[1] / m];
            }
        }
        if let Some(pi) = &self.left_null {
            let (mut s, mut w) = ([0.0; 2], 0.0);
            for (b, p) in rhs.iter().zip(pi) {
                s = [s[0] + p * b[0], s[1] + p * b[1]];
                w += p;
            }
            let c = [s[0] / w, s[1] / w];
            for b in rhs.iter_mut() {
                *b = [b[0] - c[0], b[1] - c[1]];
            }
        }
        for (r, &i) in self.free.iter().enumerate() {
            let b = rhs[i as usize];
            x[(r, 0)] = b[0];
            x[(r, 1)] = b[1];
        }
        for &(r, k, a) in &self.coupling {
            let pos = self.fixed.iter().position(|&f| f == k).map(|p| fixed_uv[p]).unwrap_or(q[k as usize]);
            x[(r as usize, 0)] -= a * pos[0];
            x[(r as usize, 1)] -= a * pos[1];
        }
        self.factor.solve_in_place(x.as_mut());
        for (r, &i) in self.free.iter().enumerate() {
            q[i as usize] = [x[(r, 0)], x[(r, 1)]];
        }
        for (p, &f) in self.fixed.iter().enumerate() {
            q[f as usize] = fixed_uv[p];
        }
    }
}
