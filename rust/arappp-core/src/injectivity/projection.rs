//! The per-triangle second-order models of ψ(J) ([`crate::injectivity::energy`])
//! that the projected-Newton and SLIM polishes assemble: the PSD projection of
//! ψ's Hessian in closed form, and SLIM's reweighted quadratic proxy.

use crate::injectivity::energy::Psi;
use crate::local::fitting::signed_svd;

/// PSD-projected Hessian of ψ with respect to vec(J) (row-major), det J > 0,
/// from the closed-form eigensystem of an isotropic 2D energy (Smith, de
/// Goes and Kim 2019, §4): with J = U diag(σ1, σ2) Vᵀ, the twist
/// U[[0,−1],[1,0]]Vᵀ/√2 has eigenvalue (ψ₁ + ψ₂)/(σ1 + σ2), the flip
/// U[[0,1],[1,0]]Vᵀ/√2 has (ψ₁ − ψ₂)/(σ1 − σ2), and the two scalings
/// U diag(x, y) Vᵀ are the eigenvectors (x, y) of the 2×2 Hessian in σ.
/// Returned as its eigenpairs (λ, q), λ already clamped at 0, so the
/// projected Hessian is Σ λ q qᵀ. Pulled back to the 6 UV coordinates as
/// Σ λ (Gq)(Gq)ᵀ, a face's block costs a quarter of the products of forming
/// Gᵀ H G from an assembled 4×4.
pub(crate) fn psi_projected_modes(j: &[f64; 4], kk: Psi) -> [(f64, [f64; 4]); 4] {
    let (phi, s1, s2, theta) = signed_svd(*j);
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

/// SLIM's quadratic proxy of ψ at J: (M, M·vec(R)) with M = (WᵀW) ⊗ I₂ in
/// row-major vec(J) order, so the proxy is (vec J − vec R)ᵀ M (vec J − vec R).
pub(crate) fn slim_proxy(j: &[f64; 4]) -> ([[f64; 4]; 4], [f64; 4]) {
    let (phi, s1, s2, theta) = signed_svd(*j);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::injectivity::energy::{psi_grad, PolishEnergy};

    /// Eigen-decomposition of a symmetric 4×4 matrix by cyclic Jacobi rotations:
    /// returns (eigenvalues, eigenvectors as columns of `v`).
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

    /// Σ λ q qᵀ of [`psi_projected_modes`].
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

    #[test]
    fn signed_svd_reconstructs() {
        for j in [[1.0, 0.3, -0.2, 0.7], [2.0, -1.0, 0.5, 0.1], [0.0, 1.0, -1.0, 0.0], [0.3, 0.2, 0.9, -0.4]] {
            let (phi, s1, s2, th) = signed_svd(j);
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
    fn psi_hessian_matches_finite_differences_of_the_gradient() {
        // ψ's gradient against finite differences is energy.rs's test; here its Hessian and projection.
        let h = 1e-6;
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
