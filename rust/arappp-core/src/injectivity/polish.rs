//! Locally injective polish: minimise the symmetric Dirichlet energy
//!
//! E(uv) = Σ_t A_t (‖J_t‖² + ‖J_t⁻¹‖²) / Σ_t A_t            (4 at an isometry)
//!
//! from a flip-free map, free boundary, never creating a flip. This is the
//! energy Blender's Minimum Stretch (SLIM) minimises. It is a barrier: it goes
//! to +∞ as any triangle collapses, so a descent method whose steps stay
//! inside the flip-free region (each step capped by
//! [`crate::injectivity::step::max_injective_step`], then Armijo backtracking on E)
//! keeps every triangle positively oriented and never increases E.
//!
//! Two descent directions, [`PolishMethod`]:
//! * projected Newton (Teran et al. 2005; Smith et al. 2019): per-triangle
//!   Hessian of ψ(J) = ‖J‖² + ‖J‖²/det(J)² in the 4 entries of J, its negative
//!   eigenvalues clamped to 0, pulled back to the 6 UV coordinates;
//! * SLIM (Rabinovich et al. 2017): the reweighted proxy Σ A ‖W(J − R)‖² with
//!   W² = U diag((1+σ)(1+σ²)/σ³) Uᵀ, whose gradient matches E at the current
//!   map; its minimiser is one sparse solve.
//!
//! Both assemble the same 2V×2V symmetric system (dof 2v + s, s = 0 for u,
//! 1 for v), factor it with faer's sparse Cholesky on a symbolic analysis
//! computed once (the pattern never changes, the values do every iteration).

use crate::analysis::metrics::ordered_reduce;
use crate::error::MeshError;
use crate::global::factor::PatternCholesky;
use crate::injectivity::step::{lerp_map, max_injective_step, signed_area2};
use crate::mesh::geometry::{corner_lengths, mollify, triangle_area};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use rayon::prelude::*;
use std::time::Instant;

/// Descent direction of [`polish_symmetric_dirichlet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PolishMethod {
    /// Newton on the per-triangle PSD-projected Hessian (Teran et al. 2005).
    ProjectedNewton,
    /// Scalable locally injective mappings (Rabinovich et al. 2017).
    Slim,
}

/// Energy the polish minimises; all are barriers (+∞ at a collapsed triangle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PolishEnergy {
    /// Σ A (‖J‖² + ‖J⁻¹‖²): symmetric Dirichlet, Blender's Minimum Stretch.
    SymmetricDirichlet,
    /// Σ A (‖J⁻¹‖² + det J): minimising it minimises Sander et al.'s (2001)
    /// L² stretch, (Σ A‖J⁻¹‖²)·(Σ A det J) up to scale, since a uniform scale
    /// s turns a + b into a/s² + s²b whose minimum over s is 2√(ab). Nothing
    /// penalises shrinking, so area distortion can be higher than with
    /// [`PolishEnergy::SymmetricDirichlet`]. Projected Newton only.
    Stretch,
    /// Σ A ((1 − t)‖J‖² + ‖J⁻¹‖² + t·det J), t ∈ [0, 1]: between the two
    /// above (t = 0 symmetric Dirichlet, t = 1 stretch). Projected Newton only.
    Blend(f64),
}

impl PolishEnergy {
    /// (a, b) of ψ(J) = a‖J‖² + ‖J‖²/det² + b·det, since ‖J⁻¹‖² = ‖J‖²/det² in 2D.
    fn coefficients(self) -> Psi {
        match self {
            PolishEnergy::SymmetricDirichlet => Psi { a: 1.0, b: 0.0 },
            PolishEnergy::Stretch => Psi { a: 0.0, b: 1.0 },
            PolishEnergy::Blend(t) => {
                let t = t.clamp(0.0, 1.0);
                Psi { a: 1.0 - t, b: t }
            }
        }
    }
}

/// ψ(J) = a‖J‖² + ‖J‖²/det² + b·det.
#[derive(Debug, Clone, Copy)]
struct Psi {
    a: f64,
    b: f64,
}

/// Options of [`polish_symmetric_dirichlet`].
#[derive(Debug, Clone, PartialEq)]
pub struct PolishOptions {
    pub method: PolishMethod,
    pub energy: PolishEnergy,
    /// Upper bound on descent iterations.
    pub max_iterations: usize,
    /// Stop when one iteration lowers E by less than this fraction of E.
    pub tolerance: f64,
    /// Armijo sufficient-decrease constant.
    pub armijo: f64,
    /// Rescale the start uniformly to the E-optimal size before iterating
    /// (a uniform scale cannot flip anything, and E penalises size).
    pub rescale: bool,
}

impl Default for PolishOptions {
    fn default() -> Self {
        PolishOptions {
            method: PolishMethod::ProjectedNewton,
            energy: PolishEnergy::SymmetricDirichlet,
            max_iterations: 100,
            tolerance: 1e-6,
            armijo: 1e-4,
            rescale: true,
        }
    }
}

/// What [`polish_symmetric_dirichlet`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolishReport {
    /// E of the start (after the rescale), then after every iteration.
    pub energy: Vec<f64>,
    /// Accepted step α of every iteration.
    pub steps: Vec<f64>,
    /// Injective cap `max_injective_step` of every iteration.
    pub max_steps: Vec<f64>,
    /// E of the start before the rescale.
    pub initial_energy: f64,
    /// The uniform scale applied to the start (1 if `rescale` is off).
    pub initial_scale: f64,
    pub iterations: usize,
    /// True when the relative decrease fell below `tolerance`.
    pub converged: bool,
    pub seconds: f64,
}

/// Rest shape of every triangle in its own 2D frame.
struct Rest {
    /// Area weight A_t / Σ A.
    weight: Vec<f64>,
    /// grad[t][k]: ∇ of the hat function of corner k, so J = Σ_k uv_k ⊗ grad[t][k] (2×2).
    grad: Vec<[[f64; 2]; 3]>,
}

/// Rest triangles from the mollified 3D edge lengths of
/// [`crate::mesh::geometry::mollify`] (Sharp & Crane 2020, §4.5), so zero-area and
/// needle triangles get a small but valid rest shape and a finite energy.
fn rest_triangles(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Rest {
    let mut lengths = corner_lengths(positions, faces);
    mollify(&mut lengths);
    let area: Vec<f64> = lengths.iter().map(|&l| triangle_area(l)).collect();
    let total: f64 = area.iter().sum();
    let grad = lengths
        .iter()
        .zip(&area)
        .map(|(l, &a)| {
            let (l0, l1, l2) = (l[0], l[1], l[2]);
            // Corner 0 at the origin, corner 1 at (l2, 0), corner 2 at (cx, cy), cy > 0.
            let cx = (l2 * l2 + l1 * l1 - l0 * l0) / (2.0 * l2);
            let cy = 2.0 * a / l2;
            // X = [e1 e2] = [[l2, cx], [0, cy]]; rows of X⁻¹ are the gradients of corners 1, 2.
            let g1 = [1.0 / l2, -cx / (l2 * cy)];
            let g2 = [0.0, 1.0 / cy];
            [[-g1[0] - g2[0], -g1[1] - g2[1]], g1, g2]
        })
        .collect();
    Rest { weight: area.iter().map(|a| a / total).collect(), grad }
}

/// J of triangle `t`, row-major [J00, J01, J10, J11] (rows u, v).
#[inline]
fn jacobian(rest: &Rest, t: usize, f: [u32; 3], uv: &[[f64; 2]]) -> [f64; 4] {
    let g = &rest.grad[t];
    let mut j = [0.0; 4];
    for k in 0..3 {
        let x = uv[f[k] as usize];
        for s in 0..2 {
            for c in 0..2 {
                j[2 * s + c] += x[s] * g[k][c];
            }
        }
    }
    j
}

/// ψ(J) = a‖J‖² + ‖J‖²/det² + b·det; +∞ unless det J > 0.
#[inline]
fn psi(j: &[f64; 4], k: Psi) -> f64 {
    let det = j[0] * j[3] - j[1] * j[2];
    if !(det > 0.0) {
        return f64::INFINITY;
    }
    let fro = j.iter().map(|x| x * x).sum::<f64>();
    k.a * fro + fro / (det * det) + k.b * det
}

/// Symmetric Dirichlet energy of `uv` (#V×2) over `faces` (#F×3) of
/// `positions` (#V×3), area-normalised: 4 at an isometry, +∞ if any face is
/// flipped or degenerate. Rest shapes use the mollified edge lengths of
/// [`crate::mesh::geometry::mollify`].
pub fn symmetric_dirichlet_energy(positions: &[[f64; 3]], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> f64 {
    let rest = rest_triangles(positions, faces);
    energy(&rest, faces, uv, PolishEnergy::SymmetricDirichlet.coefficients())
}

/// Summed in a fixed order (rayon's `sum` adds in an order that depends on
/// scheduling, and E decides the line search, so the map would too).
fn energy(rest: &Rest, faces: &[[u32; 3]], uv: &[[f64; 2]], k: Psi) -> f64 {
    ordered_reduce(faces.len(), 0.0, |t| rest.weight[t] * psi(&jacobian(rest, t, faces[t], uv), k), |a, b| a + b)
}

/// Eigen-decomposition of a symmetric 4×4 matrix by cyclic Jacobi rotations:
/// returns (eigenvalues, eigenvectors as columns of `v`).
#[cfg(test)]
fn eigen_sym4(mut a: [[f64; 4]; 4]) -> ([f64; 4], [[f64; 4]; 4]) {
    let mut v = [[0.0; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..30 {
        let off: f64 = (0..4).flat_map(|p| ((p + 1)..4).map(move |q| (p, q))).map(|(p, q)| a[p][q] * a[p][q]).sum();
        let diag: f64 = (0..4).map(|p| a[p][p] * a[p][p]).sum();
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for p in 0..4 {
            for q in (p + 1)..4 {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..4 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ([a[0][0], a[1][1], a[2][2], a[3][3]], v)
}

/// Gradient and PSD-projected Hessian of ψ with respect to vec(J), by cyclic
/// Jacobi on the full 4×4 Hessian: the reference [`psi_projected_hessian`]
/// is checked against.
#[cfg(test)]
fn psi_derivatives(j: &[f64; 4], kk: Psi) -> ([f64; 4], [[f64; 4]; 4]) {
    let det = j[0] * j[3] - j[1] * j[2];
    let fro = j.iter().map(|x| x * x).sum::<f64>();
    let gd = [j[3], -j[2], -j[1], j[0]];
    let (id2, id3, id4) = (det.powi(-2), det.powi(-3), det.powi(-4));
    let g = psi_grad(j, kk);
    let mut h = [[0.0; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            h[r][c] = -4.0 * id3 * (j[r] * gd[c] + gd[r] * j[c]) + 6.0 * fro * id4 * gd[r] * gd[c];
        }
        h[r][r] += 2.0 * (kk.a + id2);
    }
    // Hessian of det: ∂²/∂J00∂J11 = 1, ∂²/∂J01∂J10 = −1.
    let k = kk.b - 2.0 * fro * id3;
    h[0][3] += k;
    h[3][0] += k;
    h[1][2] -= k;
    h[2][1] -= k;
    let (lambda, v) = eigen_sym4(h);
    let mut p = [[0.0; 4]; 4];
    for (e, &l) in lambda.iter().enumerate() {
        if l > 0.0 {
            for r in 0..4 {
                for c in 0..4 {
                    p[r][c] += l * v[r][e] * v[c][e];
                }
            }
        }
    }
    (g, p)
}

/// PSD-projected Hessian of ψ with respect to vec(J) (row-major), det J > 0,
/// from the closed-form eigensystem of an isotropic 2D energy (Smith, de
/// Goes and Kim 2019, §4): with J = U diag(σ1, σ2) Vᵀ, the twist
/// U[[0,−1],[1,0]]Vᵀ/√2 has eigenvalue (ψ₁ + ψ₂)/(σ1 + σ2), the flip
/// U[[0,1],[1,0]]Vᵀ/√2 has (ψ₁ − ψ₂)/(σ1 − σ2), and the two scalings
/// U diag(x, y) Vᵀ are the eigenvectors (x, y) of the 2×2 Hessian in σ.
/// Measured, the iterative 4×4 Jacobi decomposition this replaces was half
/// of the polish's time per iteration.
#[cfg(test)]
fn psi_projected_hessian(j: &[f64; 4], kk: Psi) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (l, q) in psi_projected_modes(j, kk) {
        for r in 0..4 {
            for c in 0..4 {
                out[r][c] += l * q[r] * q[c];
            }
        }
    }
    out
}

/// The eigenpairs (λ, q) of [`psi_projected_hessian`], λ already clamped at
/// 0, so the projected Hessian is Σ λ q qᵀ. Pulled back to the 6 UV
/// coordinates as Σ λ (Gq)(Gq)ᵀ, a face's block costs a quarter of the
/// products of forming Gᵀ H G from the assembled 4×4.
fn psi_projected_modes(j: &[f64; 4], kk: Psi) -> [(f64, [f64; 4]); 4] {
    let (phi, s1, s2, theta) = svd2(j);
    let p = s1 * s2;
    let p3 = p * p * p;
    // ψ(σ) = a(σ1² + σ2²) + σ1⁻² + σ2⁻² + b·σ1σ2; the differences divide out exactly.
    let twist = 2.0 * kk.a + kk.b - 2.0 * (s1 * s1 - p + s2 * s2) / p3;
    let flip = 2.0 * kk.a - kk.b + 2.0 * (s1 * s1 + p + s2 * s2) / p3;
    let (h11, h22, h12) = (2.0 * kk.a + 6.0 / s1.powi(4), 2.0 * kk.a + 6.0 / s2.powi(4), kk.b);
    // Eigen-decomposition of [[h11, h12], [h12, h22]].
    let mean = 0.5 * (h11 + h22);
    let rad = (0.25 * (h11 - h22) * (h11 - h22) + h12 * h12).sqrt();
    let (l1, l2) = (mean + rad, mean - rad);
    // Unit eigenvector of l1: angle ω with tan 2ω = 2h12/(h11 − h22).
    let omega = 0.5 * (2.0 * h12).atan2(h11 - h22);
    let (co, so) = (omega.cos(), omega.sin());
    let (cu, su) = (phi.cos(), phi.sin());
    let (cv, sv) = (theta.cos(), theta.sin());
    let u = [[cu, -su], [su, cu]];
    let vt = [[cv, -sv], [sv, cv]];
    // vec(U A Vᵀ), row-major.
    let mode = |a: [[f64; 2]; 2]| -> [f64; 4] {
        let mut out = [0.0; 4];
        for r in 0..2 {
            for c in 0..2 {
                let mut x = 0.0;
                for k in 0..2 {
                    for l in 0..2 {
                        x += u[r][k] * a[k][l] * vt[l][c];
                    }
                }
                out[2 * r + c] = x;
            }
        }
        out
    };
    let h = std::f64::consts::FRAC_1_SQRT_2;
    [
        (l1.max(0.0), mode([[co, 0.0], [0.0, so]])),
        (l2.max(0.0), mode([[-so, 0.0], [0.0, co]])),
        (twist.max(0.0), mode([[0.0, -h], [h, 0.0]])),
        (flip.max(0.0), mode([[0.0, h], [h, 0.0]])),
    ]
}

/// Signed 2×2 SVD J = Rot(φ) diag(σ1, σ2) Rot(ϑ), σ1 ≥ |σ2|, σ2 < 0 iff det J < 0.
/// Returns (φ, σ1, σ2, ϑ).
pub(crate) fn svd2(j: &[f64; 4]) -> (f64, f64, f64, f64) {
    let (a, b, c, d) = (j[0], j[1], j[2], j[3]);
    let e = 0.5 * (a + d);
    let f = 0.5 * (a - d);
    let g = 0.5 * (c + b);
    let h = 0.5 * (c - b);
    let q = e.hypot(h);
    let r = f.hypot(g);
    let a1 = g.atan2(f);
    let a2 = h.atan2(e);
    (0.5 * (a2 + a1), q + r, q - r, 0.5 * (a2 - a1))
}

/// SLIM's quadratic proxy of ψ at J: (M, M·vec(R)) with M = (WᵀW) ⊗ I₂ in
/// row-major vec(J) order, so the proxy is (vec J − vec R)ᵀ M (vec J − vec R).
fn slim_proxy(j: &[f64; 4]) -> ([[f64; 4]; 4], [f64; 4]) {
    let (phi, s1, s2, theta) = svd2(j);
    let w2 = |s: f64| (1.0 + s) * (1.0 + s * s) / (s * s * s);
    let (w1, w2) = (w2(s1), w2(s2));
    let (cu, su) = (phi.cos(), phi.sin());
    // WᵀW = U diag(w1, w2) Uᵀ, U = Rot(φ).
    let ww = [[w1 * cu * cu + w2 * su * su, (w1 - w2) * cu * su], [(w1 - w2) * cu * su, w1 * su * su + w2 * cu * cu]];
    // Closest rotation R = U Vᵀ = Rot(φ + ϑ).
    let (cr, sr) = ((phi + theta).cos(), (phi + theta).sin());
    let rot = [cr, -sr, sr, cr];
    let mut m = [[0.0; 4]; 4];
    for s in 0..2 {
        for s2 in 0..2 {
            for c in 0..2 {
                m[2 * s + c][2 * s2 + c] = ww[s][s2];
            }
        }
    }
    let mut mr = [0.0; 4];
    for r in 0..4 {
        for c in 0..4 {
            mr[r] += m[r][c] * rot[c];
        }
    }
    (m, mr)
}

/// Per-triangle terms of one iteration: 6-gradient, 21 lower-triangle
/// entries of the 6×6 system block, 6 right-hand-side entries (SLIM only).
struct FaceTerms {
    grad: [f64; 6],
    block: [f64; 21],
    rhs: [f64; 6],
}

/// Lower-triangle local pairs (l1, l2) of a face in a fixed order; local dof
/// l = 2k + s maps to global 2·f[k] + s.
fn lower_pairs(f: [u32; 3]) -> [(usize, usize); 21] {
    let global = |l: usize| 2 * f[l / 2] as usize + l % 2;
    let mut out = [(0, 0); 21];
    let mut n = 0;
    for l1 in 0..6 {
        for l2 in 0..6 {
            if global(l1) >= global(l2) {
                out[n] = (l1, l2);
                n += 1;
            }
        }
    }
    debug_assert_eq!(n, 21);
    out
}

fn face_terms(
    rest: &Rest,
    t: usize,
    pairs: &[(usize, usize); 21],
    f: [u32; 3],
    uv: &[[f64; 2]],
    method: PolishMethod,
    k: Psi,
) -> FaceTerms {
    let j = jacobian(rest, t, f, uv);
    let w = rest.weight[t];
    let gr = &rest.grad[t];
    let g4 = psi_grad(&j, k);
    // G·x for x in vec(J) coordinates: the pull-back to the 6 UV coordinates.
    let pull = |x: &[f64; 4]| -> [f64; 6] {
        let mut out = [0.0; 6];
        for k in 0..3 {
            for s in 0..2 {
                out[2 * k + s] = gr[k][0] * x[2 * s] + gr[k][1] * x[2 * s + 1];
            }
        }
        out
    };
    let mut block = [0.0; 21];
    let mut rhs = [0.0; 6];
    match method {
        PolishMethod::ProjectedNewton => {
            for (l, q) in psi_projected_modes(&j, k) {
                if l > 0.0 {
                    let gq = pull(&q);
                    let wl = w * l;
                    for (b, &(l1, l2)) in block.iter_mut().zip(pairs) {
                        *b += wl * gq[l1] * gq[l2];
                    }
                }
            }
        }
        PolishMethod::Slim => {
            let (h4, r4) = slim_proxy(&j);
            rhs = pull(&r4).map(|x| w * x);
            for (b, &(l1, l2)) in block.iter_mut().zip(pairs) {
                let (k1, s1, k2, s2) = (l1 / 2, l1 % 2, l2 / 2, l2 % 2);
                let mut v = 0.0;
                for c1 in 0..2 {
                    for c2 in 0..2 {
                        v += gr[k1][c1] * h4[2 * s1 + c1][2 * s2 + c2] * gr[k2][c2];
                    }
                }
                *b = w * v;
            }
        }
    }
    FaceTerms { grad: pull(&g4).map(|x| w * x), block, rhs }
}

fn psi_grad(j: &[f64; 4], k: Psi) -> [f64; 4] {
    let det = j[0] * j[3] - j[1] * j[2];
    let fro = j.iter().map(|x| x * x).sum::<f64>();
    let gd = [j[3], -j[2], -j[1], j[0]];
    let (id2, id3) = (det.powi(-2), det.powi(-3));
    let mut g = [0.0; 4];
    for i in 0..4 {
        g[i] = 2.0 * j[i] * (k.a + id2) + (k.b - 2.0 * fro * id3) * gd[i];
    }
    g
}

/// The lower-triangle pattern of the polish's system from the 21 lower
/// pairs of every face and the 2V diagonal after them, and for each of those
/// entries its place in the compressed-column values (duplicates share one).
fn lower_pattern(n: usize, faces: &[[u32; 3]], pairs_per_face: &[[(usize, usize); 21]]) -> (SymbolicSparseColMat<usize>, Vec<usize>) {
    let mut entries: Vec<(usize, usize)> = Vec::with_capacity(21 * faces.len() + n);
    for (f, pairs) in faces.iter().zip(pairs_per_face) {
        for &(l1, l2) in pairs {
            entries.push((2 * f[l1 / 2] as usize + l1 % 2, 2 * f[l2 / 2] as usize + l2 % 2));
        }
    }
    entries.extend((0..n).map(|i| (i, i)));
    // Bucketed by column (entries in list order), then each column's few
    // entries sorted by row and list order, so an entry's duplicates are
    // summed in the order they were listed.
    let mut start = vec![0usize; n + 1];
    for &(_, col) in &entries {
        start[col + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    let mut order = vec![0usize; entries.len()];
    let mut next = start.clone();
    for (m, &(_, col)) in entries.iter().enumerate() {
        order[next[col]] = m;
        next[col] += 1;
    }
    let mut col_ptr = vec![0usize; n + 1];
    let mut row_idx = Vec::with_capacity(entries.len() / 2);
    let mut slot = vec![0usize; entries.len()];
    for c in 0..n {
        let bucket = &mut order[start[c]..start[c + 1]];
        bucket.sort_unstable_by_key(|&m| (entries[m].0, m));
        let mut last = None;
        for &m in bucket.iter() {
            let row = entries[m].0;
            if last != Some(row) {
                row_idx.push(row);
                last = Some(row);
            }
            slot[m] = row_idx.len() - 1;
        }
        col_ptr[c + 1] = row_idx.len();
    }
    (SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx), slot)
}

fn check_inputs(positions: &[[f64; 3]], faces: &[[u32; 3]], uv: &[[f64; 2]]) -> Result<(), MeshError> {
    if faces.is_empty() {
        return Err(MeshError::Empty { vertices: positions.len(), faces: 0 });
    }
    if uv.len() != positions.len() {
        return Err(MeshError::ShapeMismatch(format!("{} UVs for {} vertices", uv.len(), positions.len())));
    }
    for (face, f) in faces.iter().enumerate() {
        for &index in f {
            if index as usize >= positions.len() {
                return Err(MeshError::IndexOutOfRange { face, index: index as i64, vertex_count: positions.len() });
            }
        }
    }
    for (vertex, p) in positions.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(MeshError::NonFiniteCoordinate { vertex, position: *p });
        }
    }
    Ok(())
}

/// Minimises the symmetric Dirichlet energy of the flip-free map `uv` (#V×2)
/// of `faces` (#F×3) over `positions` (#V×3), in place, free boundary.
///
/// Every iterate is flip-free and E never increases: each direction is capped
/// by [`max_injective_step`] (Smith & Schaefer 2015) and then backtracked
/// until Armijo's condition holds. The translation null space is removed by a
/// proximal term 1e-8·mean(diag)·‖Δuv‖² in the system. Vertices on no face
/// keep their UV.
///
/// Errors: shape mismatch, index out of range, non-finite coordinates, and a
/// start with a flipped or degenerate face (`InvalidOption`, naming it).
pub fn polish_symmetric_dirichlet(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uv: &mut [[f64; 2]],
    options: &PolishOptions,
) -> Result<PolishReport, MeshError> {
    polish_symmetric_dirichlet_with_fixed(positions, faces, &[], uv, options)
}

/// As [`polish_symmetric_dirichlet`], holding the vertices `fixed` where
/// `uv` has them (pins). With any vertex fixed the start is not rescaled,
/// since a scale would move the fixed vertices.
pub fn polish_symmetric_dirichlet_with_fixed(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    fixed: &[u32],
    uv: &mut [[f64; 2]],
    options: &PolishOptions,
) -> Result<PolishReport, MeshError> {
    let clock = Instant::now();
    check_inputs(positions, faces, uv)?;
    let mut system = PolishSystem::new(positions, faces)?;
    polish_with_system(&mut system, positions, faces, fixed, uv, options, clock)
}

/// What every polish of one mesh shares, whatever its energy, start or
/// fixed vertices: the rest shapes, the system's pattern and its symbolic
/// Cholesky (the no-flip strategy polishes one mesh two or more times, the
/// pinned start up to [`crate::strategies::pinstart::MAX_ROUNDS`] times).
pub(crate) struct PolishSystem {
    rest: Rest,
    pairs_per_face: Vec<[(usize, usize); 21]>,
    symbolic: SymbolicSparseColMat<usize>,
    /// Each of the 21 entries per face, then of the 2V diagonal (proximal
    /// term): its place in the compressed-column values.
    slot: Vec<usize>,
    cholesky: PatternCholesky,
}

impl PolishSystem {
    /// For `faces` over `positions`; errors as [`polish_symmetric_dirichlet`]'s input checks.
    pub(crate) fn new(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<PolishSystem, MeshError> {
        check_inputs(positions, faces, &vec![[0.0; 2]; positions.len()])?;
        let rest = rest_triangles(positions, faces);
        let pairs_per_face: Vec<[(usize, usize); 21]> = faces.iter().map(|&f| lower_pairs(f)).collect();
        let (symbolic, slot) = lower_pattern(2 * positions.len(), faces, &pairs_per_face);
        let cholesky = PatternCholesky::new(symbolic.as_ref())?;
        Ok(PolishSystem { rest, pairs_per_face, symbolic, slot, cholesky })
    }
}

/// [`polish_symmetric_dirichlet_with_fixed`] on a [`PolishSystem`] made for these `positions` and `faces`.
pub(crate) fn polish_with_system(
    system: &mut PolishSystem,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    fixed: &[u32],
    uv: &mut [[f64; 2]],
    options: &PolishOptions,
    clock: Instant,
) -> Result<PolishReport, MeshError> {
    check_inputs(positions, faces, uv)?;
    assert_eq!(system.pairs_per_face.len(), faces.len(), "polish system made for another mesh");
    let PolishSystem { rest, pairs_per_face, symbolic, slot, cholesky } = system;
    let (rest, pairs_per_face, symbolic, slot) = (&*rest, &*pairs_per_face, &*symbolic, &*slot);
    if let Some(&v) = fixed.iter().find(|&&v| v as usize >= uv.len()) {
        return Err(MeshError::InvalidFixedVertex { vertex: v });
    }
    let mut is_fixed = vec![false; 2 * uv.len()];
    for &v in fixed {
        is_fixed[2 * v as usize] = true;
        is_fixed[2 * v as usize + 1] = true;
    }
    for (t, f) in faces.iter().enumerate() {
        let s = signed_area2(uv[f[0] as usize], uv[f[1] as usize], uv[f[2] as usize]);
        if !(s > 0.0) {
            return Err(MeshError::InvalidOption(format!("polish needs a flip-free start, but face {t} has signed UV area {}", 0.5 * s)));
        }
    }
    let mut report = PolishReport { initial_scale: 1.0, ..Default::default() };
    // SLIM's proxy weights are derived for the symmetric Dirichlet energy only.
    let method = if options.energy == PolishEnergy::SymmetricDirichlet { options.method } else { PolishMethod::ProjectedNewton };
    let k = options.energy.coefficients();
    report.initial_energy = energy(rest, faces, uv, k);

    if options.rescale && fixed.is_empty() {
        // E(s·uv) = s²·a + b/s² with a = Σ w(k.a‖J‖² + k.b·det), b = Σ w‖J⁻¹‖²: minimum at s⁴ = b/a.
        let uv_now: &[[f64; 2]] = uv;
        let (a, b) = ordered_reduce(
            faces.len(),
            (0.0, 0.0),
            |t| {
                let j = jacobian(rest, t, faces[t], uv_now);
                let fro = j.iter().map(|x| x * x).sum::<f64>();
                let det = j[0] * j[3] - j[1] * j[2];
                (rest.weight[t] * (k.a * fro + k.b * det), rest.weight[t] * fro / (det * det))
            },
            |x, y| (x.0 + y.0, x.1 + y.1),
        );
        let s = (b / a).powf(0.25);
        if s.is_finite() && s > 0.0 {
            for p in uv.iter_mut() {
                p[0] *= s;
                p[1] *= s;
            }
            report.initial_scale = s;
        }
    }
    let mut e = energy(rest, faces, uv, k);
    report.energy.push(e);

    let n = 2 * positions.len();
    // A fixed dof keeps its row and column out of the system: d = 0 there.
    let kept: Vec<bool> = faces
        .iter()
        .zip(pairs_per_face)
        .flat_map(|(f, pairs)| {
            pairs.map(|(l1, l2)| !(is_fixed[2 * f[l1 / 2] as usize + l1 % 2] || is_fixed[2 * f[l2 / 2] as usize + l2 % 2]))
        })
        .collect();

    let mut values = vec![0.0; symbolic.row_idx().len()];
    let mut terms: Vec<FaceTerms> = (0..faces.len()).map(|_| FaceTerms { grad: [0.0; 6], block: [0.0; 21], rhs: [0.0; 6] }).collect();
    let (mut grad, mut rhs, mut diag) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for _ in 0..options.max_iterations {
        terms.par_iter_mut().enumerate().for_each(|(t, out)| *out = face_terms(rest, t, &pairs_per_face[t], faces[t], uv, method, k));
        grad.fill(0.0);
        rhs.fill(0.0);
        diag.fill(0.0);
        values.fill(0.0);
        for (t, (f, term)) in faces.iter().zip(&terms).enumerate() {
            for l in 0..6 {
                let gi = 2 * f[l / 2] as usize + l % 2;
                grad[gi] += term.grad[l];
                rhs[gi] += term.rhs[l];
            }
            for (m, &(l1, l2)) in pairs_per_face[t].iter().enumerate() {
                if kept[21 * t + m] {
                    values[slot[21 * t + m]] += term.block[m];
                }
                if l1 == l2 {
                    diag[2 * f[l1 / 2] as usize + l1 % 2] += term.block[m];
                }
            }
        }
        for (i, fx) in is_fixed.iter().enumerate() {
            if *fx {
                diag[i] = 0.0;
                grad[i] = 0.0;
                rhs[i] = 0.0;
            }
        }
        let used = diag.iter().filter(|&&d| d > 0.0).count().max(1);
        let mu = 1e-8 * diag.iter().sum::<f64>() / used as f64;
        // A dof on no face has an empty row: pin it with a unit diagonal.
        for (i, d) in diag.iter().enumerate() {
            values[slot[21 * faces.len() + i]] += if *d > 0.0 { mu } else { 1.0 };
        }
        cholesky.refactor(SparseColMatRef::new(symbolic.as_ref(), &values))?;
        // Projected Newton: H d = −g. SLIM: (K + μI) x' = b + μx, d = x' − x.
        let mut d: Vec<f64> = (0..n)
            .map(|i| match method {
                PolishMethod::ProjectedNewton => -grad[i],
                PolishMethod::Slim => {
                    if diag[i] > 0.0 {
                        rhs[i] + mu * uv[i / 2][i % 2]
                    } else {
                        uv[i / 2][i % 2]
                    }
                }
            })
            .collect();
        cholesky.solve_slice(&mut d);
        if method == PolishMethod::Slim {
            for (i, x) in d.iter_mut().enumerate() {
                *x -= uv[i / 2][i % 2];
            }
        }
        let dir = d;
        let slope: f64 = dir.iter().zip(&grad).map(|(a, b)| a * b).sum();
        if !(slope < 0.0) || !dir.iter().all(|x| x.is_finite()) {
            report.converged = true;
            break;
        }
        let target: Vec<[f64; 2]> = uv.iter().enumerate().map(|(v, p)| [p[0] + dir[2 * v], p[1] + dir[2 * v + 1]]).collect();
        let alpha_max = max_injective_step(faces, uv, &target);
        report.max_steps.push(alpha_max);
        let mut alpha = alpha_max;
        let mut accepted = None;
        for _ in 0..60 {
            if alpha <= 0.0 {
                break;
            }
            let trial = lerp_map(uv, &target, alpha);
            let et = energy(rest, faces, &trial, k);
            if et.is_finite() && et <= e + options.armijo * alpha * slope {
                accepted = Some((trial, et));
                break;
            }
            alpha *= 0.5;
        }
        let Some((trial, et)) = accepted else {
            report.converged = true;
            break;
        };
        uv.copy_from_slice(&trial);
        report.steps.push(alpha);
        report.energy.push(et);
        report.iterations += 1;
        let decrease = (e - et) / e;
        e = et;
        if decrease < options.tolerance {
            report.converged = true;
            break;
        }
    }
    report.seconds = clock.elapsed().as_secs_f64();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svd2_reconstructs() {
        for j in [[1.0, 0.3, -0.2, 0.7], [2.0, -1.0, 0.5, 0.1], [0.0, 1.0, -1.0, 0.0], [0.3, 0.2, 0.9, -0.4]] {
            let (phi, s1, s2, th) = svd2(&j);
            let rot = |a: f64| [[a.cos(), -a.sin()], [a.sin(), a.cos()]];
            let (u, vt) = (rot(phi), rot(th));
            for r in 0..2 {
                for c in 0..2 {
                    let v = u[r][0] * s1 * vt[0][c] + u[r][1] * s2 * vt[1][c];
                    assert!((v - j[2 * r + c]).abs() < 1e-12, "{j:?}");
                }
            }
            assert!(s1 >= s2.abs() - 1e-12);
            let det = j[0] * j[3] - j[1] * j[2];
            assert!((s1 * s2 - det).abs() < 1e-12);
        }
    }

    #[test]
    fn psi_derivatives_match_finite_differences() {
        let j = [1.1, 0.3, -0.2, 0.8];
        let h = 1e-6;
        for energy in [PolishEnergy::SymmetricDirichlet, PolishEnergy::Stretch] {
            let k = energy.coefficients();
            let g = psi_grad(&j, k);
            for i in 0..4 {
                let (mut jp, mut jm) = (j, j);
                jp[i] += h;
                jm[i] -= h;
                let fd = (psi(&jp, k) - psi(&jm, k)) / (2.0 * h);
                assert!((fd - g[i]).abs() < 1e-6 * (1.0 + g[i].abs()), "{energy:?} grad {i}: {fd} vs {}", g[i]);
            }
        }
        let k = PolishEnergy::SymmetricDirichlet.coefficients();
        // The projection of a PSD Hessian is itself: check at an isometry, where ψ is convex.
        let (_, p) = psi_derivatives(&[1.0, 0.0, 0.0, 1.0], k);
        for i in 0..4 {
            let (mut jp, mut jm) = ([1.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
            jp[i] += h;
            jm[i] -= h;
            let (gp, gm) = (psi_grad(&jp, k), psi_grad(&jm, k));
            for k in 0..4 {
                let fd = (gp[k] - gm[k]) / (2.0 * h);
                assert!((fd - p[k][i]).abs() < 1e-5, "hess {k},{i}: {fd} vs {}", p[k][i]);
            }
        }
    }

    #[test]
    fn analytic_projection_matches_the_jacobi_projection() {
        let mut state = 0x9e3779b97f4a7c15u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let mut tried = 0;
        while tried < 300 {
            let j = [rnd(), rnd(), rnd(), rnd()];
            let det = j[0] * j[3] - j[1] * j[2];
            if det < 0.05 {
                continue;
            }
            tried += 1;
            for energy in [PolishEnergy::SymmetricDirichlet, PolishEnergy::Stretch, PolishEnergy::Blend(0.5)] {
                let k = energy.coefficients();
                let (_, reference) = psi_derivatives(&j, k);
                let analytic = psi_projected_hessian(&j, k);
                let scale = reference.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs())).max(1.0);
                for r in 0..4 {
                    for c in 0..4 {
                        assert!(
                            (reference[r][c] - analytic[r][c]).abs() < 1e-7 * scale,
                            "{energy:?} J={j:?} [{r}][{c}]: {} vs {}",
                            reference[r][c],
                            analytic[r][c]
                        );
                    }
                }
            }
        }
        // Equal singular values: the flip eigenvalue's limit.
        let j = [0.8, -0.6, 0.6, 0.8];
        let k = PolishEnergy::SymmetricDirichlet.coefficients();
        let (_, reference) = psi_derivatives(&j, k);
        let analytic = psi_projected_hessian(&j, k);
        for r in 0..4 {
            for c in 0..4 {
                assert!((reference[r][c] - analytic[r][c]).abs() < 1e-9, "rotation [{r}][{c}]");
            }
        }
    }

    #[test]
    fn eigen_sym4_reconstructs() {
        let a = [[4.0, 1.0, -2.0, 0.5], [1.0, -3.0, 0.0, 1.0], [-2.0, 0.0, 1.0, 2.0], [0.5, 1.0, 2.0, 0.0]];
        let (l, v) = eigen_sym4(a);
        for r in 0..4 {
            for c in 0..4 {
                let x: f64 = (0..4).map(|e| l[e] * v[r][e] * v[c][e]).sum();
                assert!((x - a[r][c]).abs() < 1e-10);
            }
        }
    }
}
