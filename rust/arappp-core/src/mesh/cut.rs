//! Cutting a triangle mesh along seam edges, on a corner (wedge) basis.
//!
//! Two corners at the same original vertex become the same *cut vertex* iff
//! they are connected around that vertex through faces that share a
//! non-seam, manifold edge (exactly two faces on it). So a seam splits the
//! vertices along it into one copy per side, a non-manifold edge (three or
//! more faces) is opened like a seam, and a non-manifold "bow-tie" vertex
//! gets one copy per fan. None of this needs a validated mesh: it runs before
//! [`crate::mesh::topology::Topology::new`], which then checks each island separately.
//!
//! A seam that is not an edge of the mesh is an error
//! ([`MeshError::SeamNotAnEdge`]): Blender marks seams on real edges, so a
//! pair that is not one means the ids belong to another mesh or are off by
//! one, and silently dropping it would hand back an island the user did not
//! ask for.
//!
//! One limit of indexed faces: a slit of ONE interior edge whose two ends are
//! on no other seam duplicates no vertex, so the cut mesh cannot tell it from
//! an uncut edge and it has no effect. Any seam path of two or more edges, or
//! one that reaches a boundary or another seam, is cut as drawn.

use crate::error::MeshError;

/// A mesh cut along seams: same faces in the same order, over cut vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct CutMesh {
    /// Faces over cut vertices, F×3, input face order and corner order.
    pub faces: Vec<[u32; 3]>,
    /// Original vertex of every cut vertex, length V′ ≥ V.
    ///
    /// Cut vertex `v < V` is the first copy of original vertex `v` (so an
    /// uncut mesh keeps its numbering); copies `V..V′` follow in order of
    /// first use. An original vertex on no face keeps its id and no face.
    pub original_vertex: Vec<u32>,
    /// Seam edges that were mesh edges (all of them, else an error), after
    /// removing repeats.
    pub seam_count: usize,
}

impl CutMesh {
    /// Number of cut vertices V′.
    pub fn vertex_count(&self) -> usize {
        self.original_vertex.len()
    }
}

/// Cuts `faces` (F×3 over `vertex_count` vertices) along `seams` (S×2
/// original vertex ids, either order, repeats allowed).
///
/// Errors: a face index out of range ([`MeshError::IndexOutOfRange`]), a seam
/// that is not an edge of any face ([`MeshError::SeamNotAnEdge`]). Repeated
/// vertices in a face, duplicate faces and the like pass through untouched
/// for [`crate::mesh::topology::Topology::new`] to report per island.
pub fn cut_along_seams(vertex_count: usize, faces: &[[u32; 3]], seams: &[[u32; 2]]) -> Result<CutMesh, MeshError> {
    for (f, face) in faces.iter().enumerate() {
        if let Some(&v) = face.iter().find(|&&v| v as usize >= vertex_count) {
            return Err(MeshError::IndexOutOfRange { face: f, index: v as i64, vertex_count });
        }
    }
    let mut seam_keys: Vec<(u32, u32)> = seams.iter().map(|&[a, b]| (a.min(b), a.max(b))).collect();
    seam_keys.sort_unstable();
    seam_keys.dedup();

    // Half-edges keyed by their undirected edge: (min, max, face, corner of the edge's start).
    let mut half: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (face[c], face[(c + 1) % 3]);
            if a != b {
                half.push((a.min(b), a.max(b), f as u32, c as u8));
            }
        }
    }
    // Keys are distinct (one per face corner), so the parallel sort's order is the sequential one.
    rayon::slice::ParallelSliceMut::par_sort_unstable(&mut half[..]);

    for &(a, b) in &seam_keys {
        let i = half.partition_point(|h| (h.0, h.1) < (a, b));
        if i == half.len() || (half[i].0, half[i].1) != (a, b) {
            return Err(MeshError::SeamNotAnEdge { a, b });
        }
    }

    // Union-find over corners 3f + c.
    let mut parent: Vec<u32> = (0..faces.len() as u32 * 3).collect();
    let mut s = 0;
    while s < half.len() {
        let mut e = s + 1;
        while e < half.len() && half[e].0 == half[s].0 && half[e].1 == half[s].1 {
            e += 1;
        }
        let key = (half[s].0, half[s].1);
        // Exactly two faces and not a seam: the corners at both ends are glued.
        if e - s == 2 && seam_keys.binary_search(&key).is_err() {
            let (f1, f2) = (half[s].2 as usize, half[s + 1].2 as usize);
            for v in [key.0, key.1] {
                let c1 = corner_of(&faces[f1], v);
                let c2 = corner_of(&faces[f2], v);
                union(&mut parent, (3 * f1 + c1) as u32, (3 * f2 + c2) as u32);
            }
        }
        s = e;
    }

    // The class holding an original vertex's first corner keeps its id.
    let mut original_vertex: Vec<u32> = (0..vertex_count as u32).collect();
    let mut first_class = vec![u32::MAX; vertex_count];
    let mut class_vertex = vec![u32::MAX; faces.len() * 3];
    let mut cut_faces = Vec::with_capacity(faces.len());
    for (f, face) in faces.iter().enumerate() {
        let mut out = [0u32; 3];
        for c in 0..3 {
            let v = face[c] as usize;
            let root = find(&mut parent, (3 * f + c) as u32) as usize;
            if class_vertex[root] == u32::MAX {
                class_vertex[root] = if first_class[v] == u32::MAX {
                    first_class[v] = root as u32;
                    v as u32
                } else {
                    original_vertex.push(v as u32);
                    (original_vertex.len() - 1) as u32
                };
            }
            out[c] = class_vertex[root];
        }
        cut_faces.push(out);
    }
    Ok(CutMesh { faces: cut_faces, original_vertex, seam_count: seam_keys.len() })
}

/// Corner of `face` at vertex `v` (first one if repeated).
fn corner_of(face: &[u32; 3], v: u32) -> usize {
    face.iter().position(|&w| w == v).expect("vertex of the shared edge is in the face")
}

pub(crate) fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

pub(crate) fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // Keep the smaller root: class order then follows corner order.
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing edge (1, 2).
    const QUAD: [[u32; 3]; 2] = [[0, 1, 2], [2, 1, 3]];

    #[test]
    fn uncut_mesh_keeps_numbering() {
        let cut = cut_along_seams(4, &QUAD, &[]).unwrap();
        assert_eq!(cut.faces, QUAD.to_vec());
        assert_eq!(cut.original_vertex, vec![0, 1, 2, 3]);
    }

    #[test]
    fn seam_across_quad_splits_both_ends() {
        let cut = cut_along_seams(4, &QUAD, &[[2, 1]]).unwrap();
        assert_eq!(cut.faces, vec![[0, 1, 2], [4, 5, 3]]);
        assert_eq!(cut.original_vertex, vec![0, 1, 2, 3, 2, 1]);
        assert_eq!(cut.seam_count, 1);
    }

    #[test]
    fn seam_that_is_not_an_edge_is_named() {
        assert_eq!(cut_along_seams(4, &QUAD, &[[0, 3]]), Err(MeshError::SeamNotAnEdge { a: 0, b: 3 }));
        assert_eq!(cut_along_seams(4, &QUAD, &[[0, 9]]), Err(MeshError::SeamNotAnEdge { a: 0, b: 9 }));
    }

    #[test]
    fn bow_tie_vertex_is_split() {
        // Two triangles touching only at vertex 0.
        let faces = [[0, 1, 2], [0, 3, 4]];
        let cut = cut_along_seams(5, &faces, &[]).unwrap();
        assert_eq!(cut.faces, vec![[0, 1, 2], [5, 3, 4]]);
        assert_eq!(cut.original_vertex[5], 0);
    }

    #[test]
    fn non_manifold_edge_is_opened() {
        // Three triangles on edge (0, 1).
        let faces = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let cut = cut_along_seams(5, &faces, &[]).unwrap();
        assert_eq!(cut.vertex_count(), 5 + 4);
    }
}
