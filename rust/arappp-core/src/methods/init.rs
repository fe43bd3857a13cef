//! The initial map S*_0 of Algorithm 1 (§4.2): Floater's (1997)
//! shape-preserving parameterization with the boundary fixed on a circle by
//! chord length. With positive weights and a convex boundary it is a
//! bijection (Tutte 1963, Floater 2003), which makes it the flip-free start.

use crate::error::MeshError;
use crate::global::factor::{sparse_matrix, Factorization};
use crate::mesh::topology::Topology;
use faer::sparse::Triplet;
use faer::Mat;
use glam::DVec3;
use std::f64::consts::PI;

/// The start S*_0 of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InitialMap {
    /// §4.2: Floater's shape-preserving map with the boundary on a circle.
    /// Flip-free by Tutte's theorem, but far from a nearly developable
    /// patch's shape, from which local/global iterations converge slowly
    /// (a planar notched disk: angle/area 0.067/0.101 after 5 iterations).
    ShapePreserving,
    /// LSCM (Lévy et al. 2002), free boundary. Exact on developable patches,
    /// but may fold (three_peaks: 30 flipped faces).
    Lscm,
    /// LSCM when it is flip-free and its area distortion is below that of
    /// Floater's map, Floater's map otherwise: the start stays flip-free
    /// (the no-flip strategy relies on that) and near-developable islands
    /// start near their solution (the planar disk: 0/0 after 1 iteration).
    /// Islands above [`LARGE_ISLAND_FACES`](crate::global::system::LARGE_ISLAND_FACES) faces take
    /// [`InitialMap::ShapePreservingSymmetric`]: there the LSCM solve costs
    /// more than it gives (a smooth 1M-face bump: +5 s, final area distortion
    /// changed by < 1e-4), and the islands that gain most from LSCM (an
    /// artist's small, nearly flat seam islands) are far smaller.
    Auto,
    /// Floater's shape-preserving weights made symmetric, (ω_ij + ω_ji)/2,
    /// boundary on the same circle. Still a convex combination with positive
    /// weights, so still a bijection (Floater 2003) — one sparse Cholesky
    /// instead of the LU of Floater's own non-symmetric system.
    ShapePreservingSymmetric,
}

names!(InitialMap, "initial map",
    "shape_preserving" => InitialMap::ShapePreserving,
    "lscm" => InitialMap::Lscm,
    "auto" => InitialMap::Auto,
    "shape_preserving_symmetric" => InitialMap::ShapePreservingSymmetric);

/// Per-vertex UVs (V×2) of the initial map.
///
/// `weights` are normalised shape-preserving weights per slot (only interior
/// rows are used); `outer` is the boundary loop to put on the circle,
/// counter-clockwise; the circle's radius makes its area equal `area`, the 3D
/// surface area, so that UV and surface areas start comparable.
pub fn initial_map(topo: &Topology, positions: &[[f64; 3]], weights: &[f64], outer: &[u32], area: f64) -> Result<Vec<[f64; 2]>, MeshError> {
    convex_combination_map(topo, positions, weights, None, outer, area)
}

/// [`initial_map`] with the weights made symmetric, s_ij = (ω_ij + ω_ji)/2
/// (`twin`: slot j → i of every slot i → j), so the interior system is a
/// Laplacian, solved by one sparse Cholesky. Every interior vertex is still a
/// convex combination Σ_j s_ij u_j / Σ_j s_ij with positive weights, so the
/// map is still a bijection onto the disk (Floater 2003).
/// ([`crate::methods::init::InitialMap::ShapePreservingSymmetric`].)
pub fn initial_map_symmetric(
    topo: &Topology,
    positions: &[[f64; 3]],
    weights: &[f64],
    twin: &[u32],
    outer: &[u32],
    area: f64,
) -> Result<Vec<[f64; 2]>, MeshError> {
    convex_combination_map(topo, positions, weights, Some(twin), outer, area)
}

fn convex_combination_map(
    topo: &Topology,
    positions: &[[f64; 3]],
    weights: &[f64],
    twin: Option<&[u32]>,
    outer: &[u32],
    area: f64,
) -> Result<Vec<[f64; 2]>, MeshError> {
    let n = topo.vertex_count;
    let mut uv = vec![[0.0; 2]; n];
    let mut fixed = vec![false; n];
    let chord = |a: u32, b: u32| DVec3::from_array(positions[a as usize]).distance(DVec3::from_array(positions[b as usize]));
    let m = outer.len();
    let lens: Vec<f64> = (0..m).map(|k| chord(outer[k], outer[(k + 1) % m])).collect();
    let total: f64 = lens.iter().sum();
    let radius = (area / PI).sqrt().max(f64::MIN_POSITIVE);
    let mut acc = 0.0;
    for k in 0..m {
        // Equal spacing if every boundary edge has zero length.
        let t = if total > 0.0 { acc / total } else { k as f64 / m as f64 };
        let phi = 2.0 * PI * t;
        uv[outer[k] as usize] = [radius * phi.cos(), radius * phi.sin()];
        fixed[outer[k] as usize] = true;
        acc += lens[k];
    }
    // Every vertex not on the circle is a convex combination of its ring (Eq. (1)).
    let mut index = vec![u32::MAX; n];
    let mut free = Vec::new();
    for i in 0..n {
        if !fixed[i] {
            index[i] = free.len() as u32;
            free.push(i);
        }
    }
    if free.is_empty() {
        return Ok(uv);
    }
    let mut triplets = Vec::with_capacity(topo.ring_vertices.len() + free.len());
    let mut rhs = Mat::<f64>::zeros(free.len(), 2);
    for (r, &i) in free.iter().enumerate() {
        let (a, b) = (topo.ring_offsets[i] as usize, topo.ring_offsets[i + 1] as usize);
        let mut diag = 0.0;
        for s in a..b {
            let j = topo.ring_vertices[s] as usize;
            let w = match twin {
                Some(t) => 0.5 * (weights[s] + weights[t[s] as usize]),
                None => weights[s],
            };
            diag += w;
            if fixed[j] {
                rhs[(r, 0)] += w * uv[j][0];
                rhs[(r, 1)] += w * uv[j][1];
            } else {
                triplets.push(Triplet::new(r, index[j] as usize, -w));
            }
        }
        // Normalised weights sum to 1; the symmetrised ones need not.
        triplets.push(Triplet::new(r, r, if twin.is_some() { diag } else { 1.0 }));
    }
    // Assembled, the triplets go before the factorization's fill is allocated.
    let matrix = sparse_matrix(free.len(), &triplets)?;
    drop(triplets);
    let mut factor = match twin {
        // Positive weights and at least one boundary neighbour somewhere: positive definite.
        Some(_) => Factorization::cholesky_of(&matrix).or_else(|_| Factorization::lu_of(&matrix))?,
        None => Factorization::lu_of(&matrix)?,
    };
    drop(matrix);
    factor.solve_in_place(rhs.as_mut());
    for (r, &i) in free.iter().enumerate() {
        uv[i] = [rhs[(r, 0)], rhs[(r, 1)]];
        if !(uv[i][0].is_finite() && uv[i][1].is_finite()) {
            return Err(MeshError::NonFiniteResult { vertex: i as u32 });
        }
    }
    Ok(uv)
}
