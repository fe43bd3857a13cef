//! The distortion energies of the flip-free polish, per triangle and summed:
//!
//! E(uv) = Σ_t w_t ψ(J_t),   w_t = A_t / Σ A,   ψ(J) = a‖J‖² + ‖J⁻¹‖² + b·det J,
//!
//! J_t the 2×2 Jacobian of the map on triangle t in its rest frame. Every ψ
//! here is a barrier: +∞ as a triangle collapses, so a descent whose steps
//! stay flip-free never crosses a fold. ‖J⁻¹‖² = ‖J‖²/det² in 2D.

use crate::analysis::metrics::ordered_reduce;
use crate::mesh::geometry::{corner_lengths, mollify, triangle_area};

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
    pub(crate) fn coefficients(self) -> Psi {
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
pub(crate) struct Psi {
    pub(crate) a: f64,
    pub(crate) b: f64,
}

/// Rest shape of every triangle in its own 2D frame.
pub(crate) struct Rest {
    /// Area weight A_t / Σ A.
    pub(crate) weight: Vec<f64>,
    /// grad[t][k]: ∇ of the hat function of corner k, so J = Σ_k uv_k ⊗ grad[t][k] (2×2).
    pub(crate) grad: Vec<[[f64; 2]; 3]>,
}

/// Rest triangles from the mollified 3D edge lengths of
/// [`crate::mesh::geometry::mollify`] (Sharp & Crane 2020, §4.5), so zero-area and
/// needle triangles get a small but valid rest shape and a finite energy.
pub(crate) fn rest_triangles(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Rest {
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
pub(crate) fn jacobian(rest: &Rest, t: usize, f: [u32; 3], uv: &[[f64; 2]]) -> [f64; 4] {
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
pub(crate) fn psi(j: &[f64; 4], k: Psi) -> f64 {
    let det = j[0] * j[3] - j[1] * j[2];
    if !(det > 0.0) {
        return f64::INFINITY;
    }
    let fro = j.iter().map(|x| x * x).sum::<f64>();
    k.a * fro + fro / (det * det) + k.b * det
}

/// ∂ψ/∂vec(J), row-major.
pub(crate) fn psi_grad(j: &[f64; 4], k: Psi) -> [f64; 4] {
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

/// `x` (a vector in vec(J) coordinates, row-major) pulled back to the 6 UV
/// coordinates of triangle `t` (local dof 2k + s: corner k, s = 0 for u, 1 for v):
/// Gᵀx with J = G·uv.
#[inline]
pub(crate) fn pull_back(rest: &Rest, t: usize, x: &[f64; 4]) -> [f64; 6] {
    let gr = &rest.grad[t];
    let mut out = [0.0; 6];
    for k in 0..3 {
        for s in 0..2 {
            out[2 * k + s] = gr[k][0] * x[2 * s] + gr[k][1] * x[2 * s + 1];
        }
    }
    out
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
pub(crate) fn energy(rest: &Rest, faces: &[[u32; 3]], uv: &[[f64; 2]], k: Psi) -> f64 {
    ordered_reduce(faces.len(), 0.0, |t| rest.weight[t] * psi(&jacobian(rest, t, faces[t], uv), k), |a, b| a + b)
}

/// The uniform scale s minimising E(s·uv): E(s·uv) = s²a + b/s² (+ the
/// det term's s²) with a = Σ w(k.a‖J‖² + k.b·det), b = Σ w‖J⁻¹‖², so s⁴ = b/a.
pub(crate) fn optimal_scale(rest: &Rest, faces: &[[u32; 3]], uv: &[[f64; 2]], k: Psi) -> f64 {
    let (a, b) = ordered_reduce(
        faces.len(),
        (0.0, 0.0),
        |t| {
            let j = jacobian(rest, t, faces[t], uv);
            let fro = j.iter().map(|x| x * x).sum::<f64>();
            let det = j[0] * j[3] - j[1] * j[2];
            (rest.weight[t] * (k.a * fro + k.b * det), rest.weight[t] * fro / (det * det))
        },
        |x, y| (x.0 + y.0, x.1 + y.1),
    );
    (b / a).powf(0.25)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psi_gradient_matches_finite_differences() {
        let j = [1.1, 0.3, -0.2, 0.8];
        let h = 1e-6;
        for energy in [PolishEnergy::SymmetricDirichlet, PolishEnergy::Stretch, PolishEnergy::Blend(0.5)] {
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
    }
}
