//! The fitting matrix L of paper §4.2: the Frobenius-nearest matrix to a
//! Jacobian J within a prescribed family (Conclusions 1–3, Appendix).
//!
//! 2×2 matrices are `[a, b, c, d]` = [[a, b], [c, d]] (row-major).
//!
//! **Flipped or degenerate J (det J ≤ 0).** As in ARAP (Liu et al. 2008) the
//! SVD is taken with det(U Vᵀ) = +1, so the smallest singular value carries
//! the sign: σ2 ≤ 0. L is then the nearest orientation-preserving member of
//! the family: a rotation (isometric), a similarity with scale (σ1 + σ2)/2
//! clamped at ≥ 0 (conformal), or diag(δ, 1/δ) with δ the minimiser of the
//! Appendix's E(δ) for the signed σ2 (authalic). A J with σ1 = 0 (all
//! corners collapsed) has no preferred rotation: L = identity.

/// Family of the fitting matrix L (paper §4.2, Conclusions 1–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fitting {
    /// δ1 = δ2 = 1 (Conclusion 3): L is a rotation.
    Isometric,
    /// δ1 = δ2 = (σ1 + σ2)/2 (Conclusion 1): L is a similarity.
    Conformal,
    /// δ1 = δ, δ2 = 1/δ (Conclusion 2, Appendix): det L = 1.
    Authalic,
}

names!(Fitting, "fitting",
    "isometric" => Fitting::Isometric,
    "conformal" => Fitting::Conformal,
    "authalic" => Fitting::Authalic);

pub type Mat2 = [f64; 4];

/// Signed SVD of a 2×2 matrix: returns (rotation U as angle, σ1 ≥ |σ2|, σ2
/// with the sign of det J, rotation V as angle), J = R(u)·diag(σ1, σ2)·R(v)ᵀ.
#[inline]
pub fn signed_svd(j: Mat2) -> (f64, f64, f64, f64) {
    // J = similarity part + anti-similarity part: J = [[e+h, -f+g], [f+g, e-h]]
    let e = 0.5 * (j[0] + j[3]);
    let f = 0.5 * (j[2] - j[1]);
    let g = 0.5 * (j[2] + j[1]);
    let h = 0.5 * (j[0] - j[3]);
    let q = (e * e + f * f).sqrt();
    let r = (g * g + h * h).sqrt();
    let s1 = q + r;
    let s2 = q - r;
    let a1 = g.atan2(h);
    let a2 = f.atan2(e);
    let theta = 0.5 * (a2 - a1);
    let phi = 0.5 * (a2 + a1);
    // J = R(phi) diag(s1, s2) R(theta)... with V = R(-theta)ᵀ convention below.
    (phi, s1, s2, theta)
}

#[inline]
fn rot(a: f64) -> Mat2 {
    let (s, c) = a.sin_cos();
    [c, -s, s, c]
}

#[inline]
pub fn mat_mul(a: Mat2, b: Mat2) -> Mat2 {
    [a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3], a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3]]
}

/// Rebuilds U·diag(d1, d2)·Vᵀ from the angles returned by [`signed_svd`].
#[inline]
fn compose(phi: f64, d1: f64, d2: f64, theta: f64) -> Mat2 {
    mat_mul(mat_mul(rot(phi), [d1, 0.0, 0.0, d2]), rot(theta))
}

/// Singular values (σ1 ≥ σ2 ≥ 0) of a 2×2 matrix.
#[inline]
pub fn singular_values(j: Mat2) -> (f64, f64) {
    let (_, s1, s2, _) = signed_svd(j);
    (s1, s2.abs())
}

/// The fitting matrix L of J for a family (§4.2). See the module doc for det J ≤ 0.
#[inline]
pub fn fitting_matrix(j: Mat2, family: Fitting) -> Mat2 {
    if !j.iter().all(|x| x.is_finite()) {
        return [1.0, 0.0, 0.0, 1.0];
    }
    // The similarity part [[e, −f], [f, e]] of J is (σ1 + σ2)/2 · U Vᵀ with the
    // signed σ2, so the isometric and conformal fits need no trigonometry.
    let (e, f) = (0.5 * (j[0] + j[3]), 0.5 * (j[2] - j[1]));
    let q = (e * e + f * f).sqrt();
    match family {
        Fitting::Isometric if q > 0.0 => return [e / q, -f / q, f / q, e / q],
        Fitting::Conformal if q > 0.0 => return [e, -f, f, e],
        Fitting::Isometric | Fitting::Conformal => {
            // σ1 = −σ2: J is a pure reflection-like matrix with no rotation preferred.
            return if family == Fitting::Isometric { [1.0, 0.0, 0.0, 1.0] } else { [0.0; 4] };
        }
        Fitting::Authalic => {}
    }
    let (phi, s1, s2, theta) = signed_svd(j);
    if s1 <= 0.0 {
        return [1.0, 0.0, 0.0, 1.0];
    }
    match family {
        // Conclusion 3: δ1 = δ2 = 1.
        Fitting::Isometric => compose(phi, 1.0, 1.0, theta),
        // Conclusion 1: δ1 = δ2 = (σ1 + σ2)/2.
        Fitting::Conformal => {
            let d = (0.5 * (s1 + s2)).max(0.0);
            compose(phi, d, d, theta)
        }
        // Conclusion 2: δ1 = δ, δ2 = 1/δ with δ⁴ − σ1·δ³ + σ2·δ − 1 = 0 (Appendix).
        Fitting::Authalic => {
            let d = authalic_delta(s1, s2);
            compose(phi, d, 1.0 / d, theta)
        }
    }
}

/// E(δ) = (σ1 − δ)² + (σ2 − 1/δ)² of the Appendix.
#[inline]
pub fn authalic_energy(s1: f64, s2: f64, d: f64) -> f64 {
    (s1 - d).powi(2) + (s2 - 1.0 / d).powi(2)
}

/// ∂E/∂δ · δ³/2 = δ⁴ − σ1·δ³ + σ2·δ − 1 (Appendix; Conclusion 2).
#[inline]
fn authalic_quartic(s1: f64, s2: f64, d: f64) -> f64 {
    d * d * d * (d - s1) + s2 * d - 1.0
}

/// The δ > 0 minimising E(δ): the Appendix's bisection on
/// δ⁴ − σ1·δ³ + σ2·δ − 1 = 0.
///
/// For σ2 > 0 the paper's bracket [σ1, 1/σ2] (in either order) holds a sign
/// change, but may hold three roots, since E is not convex there; the bracket
/// is therefore scanned in 16 log-spaced pieces, each sign change bisected,
/// and the root of least E kept. For σ2 ≤ 0 (a flipped J after the sign fix)
/// the quartic has exactly one positive root (Descartes' rule of signs),
/// bracketed by [ε, max(σ1, 1) + 1].
pub fn authalic_delta(s1: f64, s2: f64) -> f64 {
    let (lo, hi) = if s2 > 0.0 {
        let (a, b) = (s1, 1.0 / s2);
        (a.min(b), a.max(b))
    } else {
        (1e-12, s1.max(1.0) + 1.0)
    };
    if hi - lo <= 1e-15 * hi.max(1.0) {
        return lo;
    }
    let pieces = 16;
    let ratio = (hi / lo).powf(1.0 / pieces as f64);
    let mut best = if authalic_energy(s1, s2, lo) <= authalic_energy(s1, s2, hi) { lo } else { hi };
    let mut a = lo;
    let mut fa = authalic_quartic(s1, s2, a);
    for k in 1..=pieces {
        let b = if k == pieces { hi } else { lo * ratio.powi(k) };
        let fb = authalic_quartic(s1, s2, b);
        if fa == 0.0 || fa * fb < 0.0 {
            let (mut x0, mut x1, mut f0) = (a, b, fa);
            for _ in 0..80 {
                let m = 0.5 * (x0 + x1);
                let fm = authalic_quartic(s1, s2, m);
                if (fm < 0.0) == (f0 < 0.0) {
                    x0 = m;
                    f0 = fm;
                } else {
                    x1 = m;
                }
            }
            let root = 0.5 * (x0 + x1);
            if authalic_energy(s1, s2, root) < authalic_energy(s1, s2, best) {
                best = root;
            }
        }
        a = b;
        fa = fb;
    }
    best
}
