//! Splitting a cut mesh into islands, each with compact local arrays.
//!
//! After [`crate::mesh::cut::cut_along_seams`] every cut vertex is one fan of
//! edge-connected corners, so faces that share a cut vertex are also
//! connected through edges: connectivity through shared cut vertices is
//! exactly Blender's UV islands.

use crate::error::MeshError;
use crate::mesh::cut::CutMesh;
use crate::mesh::topology::face_components;

/// One connected island of a cut mesh, in local numbering.
///
/// Local face `i` is input face `face_ids[i]` with the same corner order, so
/// corner `(i, c)` of the island is corner `(face_ids[i], c)` of the input.
#[derive(Debug, Clone, PartialEq)]
pub struct CutIsland {
    /// Faces over local vertices, F_i×3.
    pub faces: Vec<[u32; 3]>,
    /// Input face of every local face, increasing (input face order), length F_i.
    pub face_ids: Vec<u32>,
    /// Cut-mesh vertex of every local vertex, increasing, length V_i.
    pub cut_vertex: Vec<u32>,
    /// Original (input) vertex of every local vertex, length V_i. Several
    /// local vertices share one original vertex where a seam runs through it.
    pub original_vertex: Vec<u32>,
}

impl CutIsland {
    pub fn vertex_count(&self) -> usize {
        self.cut_vertex.len()
    }

    /// Positions of the local vertices, V_i×3, from the input positions.
    pub fn positions(&self, input_positions: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.original_vertex.iter().map(|&v| input_positions[v as usize]).collect()
    }

    /// Every local copy of input vertex `v` (empty if `v` is not in the island).
    pub fn copies_of(&self, v: u32) -> Vec<u32> {
        (0..self.original_vertex.len() as u32).filter(|&i| self.original_vertex[i as usize] == v).collect()
    }
}

/// The connected islands of `cut`, ordered by their first input face.
///
/// Local vertices keep the order of the cut mesh, so a mesh that is one
/// island with every vertex used and no seam comes back with its own
/// numbering (local = input ids).
pub fn cut_islands(cut: &CutMesh) -> Vec<CutIsland> {
    let (component, count) = face_components(cut.vertex_count(), &cut.faces);
    let mut face_ids: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (f, &k) in component.iter().enumerate() {
        face_ids[k as usize].push(f as u32);
    }
    let mut local = vec![u32::MAX; cut.vertex_count()];
    face_ids
        .into_iter()
        .map(|ids| {
            let mut cut_vertex: Vec<u32> = ids.iter().flat_map(|&f| cut.faces[f as usize]).collect();
            cut_vertex.sort_unstable();
            cut_vertex.dedup();
            for (i, &v) in cut_vertex.iter().enumerate() {
                local[v as usize] = i as u32;
            }
            let faces = ids.iter().map(|&f| cut.faces[f as usize].map(|v| local[v as usize])).collect();
            let original_vertex = cut_vertex.iter().map(|&v| cut.original_vertex[v as usize]).collect();
            CutIsland { faces, face_ids: ids, cut_vertex, original_vertex }
        })
        .collect()
}

/// Checks that `faces` (F×3) can be oriented consistently, by a breadth-first
/// walk that flips each face to agree with its neighbour across every edge
/// of exactly two faces.
///
/// Returns, per face, whether it must be flipped to agree with the first
/// face of its component (all `false` for a consistently oriented mesh), or
/// [`MeshError::NonOrientable`] naming the face where the walk came back
/// with the opposite orientation (a Möbius strip, a Klein bottle).
/// Local face ids: map them to input ids with [`CutIsland::face_ids`].
pub fn orientation(faces: &[[u32; 3]]) -> Result<Vec<bool>, MeshError> {
    // (min, max, forward?, face)
    let mut half: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (face[c], face[(c + 1) % 3]);
            if a != b {
                half.push((a.min(b), a.max(b), a < b, f as u32));
            }
        }
    }
    // Keys are distinct (a face has each of its edges once), so the parallel sort's order is the sequential one.
    rayon::slice::ParallelSliceMut::par_sort_unstable(&mut half[..]);
    // Face adjacency across two-face edges: (neighbour, same direction on the shared edge?).
    // At most one neighbour per edge, so three per face in place: no allocation per face.
    let mut neighbours: Vec<([(u32, bool); 3], u8)> = vec![([(0, false); 3], 0); faces.len()];
    let mut link = |f: u32, g: u32, same: bool| {
        let (list, n) = &mut neighbours[f as usize];
        if (*n as usize) < 3 {
            list[*n as usize] = (g, same);
            *n += 1;
        }
    };
    let mut s = 0;
    while s < half.len() {
        let mut e = s + 1;
        while e < half.len() && half[e].0 == half[s].0 && half[e].1 == half[s].1 {
            e += 1;
        }
        if e - s == 2 && half[s].3 != half[s + 1].3 {
            let same = half[s].2 == half[s + 1].2;
            link(half[s].3, half[s + 1].3, same);
            link(half[s + 1].3, half[s].3, same);
        }
        s = e;
    }
    let mut flip: Vec<Option<bool>> = vec![None; faces.len()];
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..faces.len() {
        if flip[seed].is_some() {
            continue;
        }
        flip[seed] = Some(false);
        queue.push_back(seed);
        while let Some(f) = queue.pop_front() {
            let mine = flip[f].unwrap();
            let (list, n) = neighbours[f];
            for &(g, same) in &list[..n as usize] {
                // Traversing a shared edge in the same direction means opposite orientations.
                let wanted = mine ^ same;
                match flip[g as usize] {
                    None => {
                        flip[g as usize] = Some(wanted);
                        queue.push_back(g as usize);
                    }
                    Some(have) if have != wanted => return Err(MeshError::NonOrientable { face: g as usize }),
                    Some(_) => {}
                }
            }
        }
    }
    Ok(flip.into_iter().map(|x| x.unwrap_or(false)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::cut::cut_along_seams;

    #[test]
    fn two_triangles_on_a_seam_are_two_islands() {
        let cut = cut_along_seams(4, &[[0, 1, 2], [2, 1, 3]], &[[1, 2]]).unwrap();
        let parts = cut_islands(&cut);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].faces, vec![[0, 1, 2]]);
        assert_eq!(parts[1].faces, vec![[1, 2, 0]]);
        assert_eq!(parts[1].original_vertex, vec![3, 2, 1]);
        assert_eq!(parts[1].face_ids, vec![1]);
    }

    #[test]
    fn mis_oriented_face_is_found_and_moebius_is_not_orientable() {
        assert_eq!(orientation(&[[0, 1, 2], [2, 1, 3]]).unwrap(), vec![false, false]);
        assert_eq!(orientation(&[[0, 1, 2], [1, 2, 3]]).unwrap(), vec![false, true]);
        // Moebius strip: a 3-quad band, the last quad glued with a twist.
        let moebius = [[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 3, 0], [2, 0, 5]];
        assert!(matches!(orientation(&moebius), Err(MeshError::NonOrientable { .. })));
    }
}
