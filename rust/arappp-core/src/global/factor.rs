//! Sparse factorization with faer, kept between solves: the matrices of the
//! global phase (§4.3) and the initial map do not change between iterations,
//! so they are factored once and only back-substituted afterwards.
//!
//! This uses faer's low-level symbolic/numeric API so that the workspace of
//! the triangular solves is allocated once, with the factorization, and every
//! later solve allocates nothing (faer's high-level `solve_in_place`
//! allocates its scratch on each call).

use crate::error::MeshError;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// faer's rayon-parallel sparse triangular solves were many times slower
/// than sequential ones on a 2-core machine (docs/notes/2026-12-22-figures-from-code-comments.md),
/// and the solver already parallelises over islands and in the local phase.
/// So faer runs sequentially.
const PAR: Par = Par::Seq;

/// Right-hand-side columns the kept workspace is sized for: u and v.
const RHS_COLUMNS: usize = 2;

/// For the baselines (LSCM, ARAP) that call faer's high-level API directly.
pub(crate) fn sequential_faer() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| faer::set_global_parallelism(PAR));
}

enum Kind {
    /// Sparse LU with partial pivoting, for the non-symmetric Eq. (6).
    Lu { symbolic: SymbolicLu<usize>, numeric: NumericLu<usize, f64> },
    /// Sparse Cholesky LLᵀ, for symmetric positive-definite systems.
    Llt { symbolic: SymbolicCholesky<usize>, values: Vec<f64> },
}

/// A factored square sparse matrix with its solve workspace.
pub struct Factorization {
    kind: Kind,
    n: usize,
    workspace: MemBuffer,
}

/// Builds an n×n sparse matrix; duplicate (row, col) entries are summed.
pub fn sparse_matrix(n: usize, triplets: &[Triplet<usize, usize, f64>]) -> Result<SparseColMat<usize, f64>, MeshError> {
    SparseColMat::try_new_from_triplets(n, n, triplets).map_err(|e| MeshError::Factorization(format!("{e:?}")))
}

fn buffer(req: StackReq) -> Result<MemBuffer, MeshError> {
    MemBuffer::try_new(req).map_err(|e| MeshError::Factorization(format!("out of memory for the factorization workspace: {e:?}")))
}

impl Factorization {
    /// Sparse LU of a general matrix.
    pub fn lu(n: usize, triplets: &[Triplet<usize, usize, f64>]) -> Result<Factorization, MeshError> {
        Factorization::lu_of(&sparse_matrix(n, triplets)?)
    }

    /// Sparse LU of an assembled square matrix (a caller that builds `a` once can free its
    /// triplets before the factorization, whose fill is the peak of memory).
    pub fn lu_of(a: &SparseColMat<usize, f64>) -> Result<Factorization, MeshError> {
        let n = a.nrows();
        let err = |e: &dyn std::fmt::Debug| MeshError::Factorization(format!("LU: {e:?}"));
        let symbolic = factorize_symbolic_lu(a.symbolic(), Default::default()).map_err(|e| err(&e))?;
        let mut numeric = NumericLu::new();
        let mut scratch = buffer(symbolic.factorize_numeric_lu_scratch::<f64>(PAR, Default::default()))?;
        symbolic
            .factorize_numeric_lu(&mut numeric, a.as_ref(), PAR, MemStack::new(&mut scratch), Default::default())
            .map_err(|e| err(&e))?;
        let workspace = buffer(StackReq::any_of(&[
            symbolic.solve_in_place_scratch::<f64>(RHS_COLUMNS, PAR),
            symbolic.solve_transpose_in_place_scratch::<f64>(RHS_COLUMNS, PAR),
        ]))?;
        Ok(Factorization { kind: Kind::Lu { symbolic, numeric }, n, workspace })
    }

    /// Sparse Cholesky of a symmetric positive-definite matrix given by both
    /// triangles (only the lower one is read).
    pub fn cholesky(n: usize, triplets: &[Triplet<usize, usize, f64>]) -> Result<Factorization, MeshError> {
        Factorization::cholesky_of(&sparse_matrix(n, triplets)?)
    }

    /// Sparse Cholesky of an assembled symmetric positive-definite matrix (see [`Factorization::lu_of`]).
    pub fn cholesky_of(a: &SparseColMat<usize, f64>) -> Result<Factorization, MeshError> {
        let n = a.nrows();
        let err = |e: &dyn std::fmt::Debug| MeshError::Factorization(format!("Cholesky: {e:?}"));
        let symbolic =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default()).map_err(|e| err(&e))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let mut scratch = buffer(symbolic.factorize_numeric_llt_scratch::<f64>(PAR, Default::default()))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                PAR,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| err(&e))?;
        let workspace = buffer(symbolic.solve_in_place_scratch::<f64>(RHS_COLUMNS, PAR))?;
        Ok(Factorization { kind: Kind::Llt { symbolic, values }, n, workspace })
    }

    /// Solves A·X = B in place; `rhs` is n×k (k ≤ 2 uses the kept workspace).
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        self.solve(rhs, false);
    }

    /// Solves Aᵀ·X = B in place.
    pub fn solve_transpose_in_place(&mut self, rhs: MatMut<'_, f64>) {
        self.solve(rhs, true);
    }

    fn solve(&mut self, rhs: MatMut<'_, f64>, transpose: bool) {
        assert_eq!(rhs.nrows(), self.n, "right-hand side has the wrong number of rows");
        if rhs.ncols() > RHS_COLUMNS {
            // Wider right-hand sides are rare (none in the solver): solve column pairs.
            let mut rhs = rhs;
            let cols = rhs.ncols();
            for c in (0..cols).step_by(RHS_COLUMNS) {
                let k = RHS_COLUMNS.min(cols - c);
                self.solve(rhs.rb_mut().subcols_mut(c, k), transpose);
            }
            return;
        }
        let stack = MemStack::new(&mut self.workspace);
        match &self.kind {
            Kind::Lu { symbolic, numeric } => {
                let lu = LuRef::new_unchecked(symbolic, numeric);
                if transpose {
                    lu.solve_transpose_in_place_with_conj(Conj::No, rhs, PAR, stack);
                } else {
                    lu.solve_in_place_with_conj(Conj::No, rhs, PAR, stack);
                }
            }
            // A symmetric matrix is its own transpose.
            Kind::Llt { symbolic, values } => LltRef::new(symbolic, values).solve_in_place_with_conj(Conj::No, rhs, PAR, stack),
        }
    }
}

/// Sparse Cholesky of a sequence of matrices with one sparsity pattern (the
/// polish's Hessians): the symbolic analysis (ordering, elimination tree,
/// supernodes) and both workspaces are made once, and every
/// [`PatternCholesky::refactor`] only recomputes the numeric factor.
pub struct PatternCholesky {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    factor_scratch: MemBuffer,
    solve_scratch: MemBuffer,
    n: usize,
}

impl PatternCholesky {
    /// Symbolic analysis of the lower triangle of `pattern` (n×n).
    pub fn new(pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>) -> Result<PatternCholesky, MeshError> {
        let err = |e: &dyn std::fmt::Debug| MeshError::Factorization(format!("Cholesky: {e:?}"));
        let symbolic =
            factorize_symbolic_cholesky(pattern, Side::Lower, SymmetricOrdering::Amd, Default::default()).map_err(|e| err(&e))?;
        let values = vec![0.0; symbolic.len_val()];
        let factor_scratch = buffer(symbolic.factorize_numeric_llt_scratch::<f64>(PAR, Default::default()))?;
        let solve_scratch = buffer(symbolic.solve_in_place_scratch::<f64>(1, PAR))?;
        Ok(PatternCholesky { n: pattern.nrows(), symbolic, values, factor_scratch, solve_scratch })
    }

    /// Numeric factorization of `a`, which must have the pattern given to [`PatternCholesky::new`].
    pub fn refactor(&mut self, a: faer::sparse::SparseColMatRef<'_, usize, f64>) -> Result<(), MeshError> {
        self.symbolic
            .factorize_numeric_llt(
                &mut self.values,
                a,
                Side::Lower,
                LltRegularization::default(),
                PAR,
                MemStack::new(&mut self.factor_scratch),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| MeshError::Factorization(format!("Cholesky: {e:?}")))
    }

    /// Solves A·x = b in place, `x` holding b on entry.
    pub fn solve_slice(&mut self, x: &mut [f64]) {
        let n = x.len();
        self.solve_in_place(MatMut::from_column_major_slice_mut(x, n, 1));
    }

    /// Solves A·x = b in place for one column.
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        assert_eq!((rhs.nrows(), rhs.ncols()), (self.n, 1), "right-hand side has the wrong shape");
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(Conj::No, rhs, PAR, MemStack::new(&mut self.solve_scratch));
    }
}
