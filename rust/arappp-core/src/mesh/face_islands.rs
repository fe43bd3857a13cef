//! Islands of the selected faces of a polygon mesh, split the way Blender's
//! Unwrap splits them, for a host (the Blender add-on) that has its mesh as
//! flat corner arrays rather than triangles.
//!
//! Two selected faces are joined across an edge only when the edge is not a
//! seam and exactly two selected face corners use it; the edge of the
//! selection and non-manifold edges therefore split islands too.
//!
//! A selected face with the same edges as another selected face (a duplicate,
//! in either orientation) joins no island: it is an island of its own, as
//! is its copy, so the other faces come out as if the copies were absent.
//! Their edges are used by the copies and any neighbour, three or more
//! corners, so nothing else joins them anyway; only the copies would join
//! each other, and a pair of faces on the same vertices is not a surface.
//!
//! The order is part of the result: islands come in the order of their lowest
//! face, and each island lists its faces in the order a depth-first walk from
//! that face visits them (last pushed, first visited; a face's neighbours
//! pushed in its corner order). The add-on numbers the solver's vertices in
//! that order, so changing it would change the solver's input and its UVs.

use crate::error::MeshError;

const NONE: u32 = u32::MAX;

/// The faces of every island, island after island.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FaceIslands {
    /// Face ids of all islands, concatenated; each island in walk order.
    pub faces: Vec<u32>,
    /// Island `i` is `faces[island_start[i]..island_start[i + 1]]`; length islands + 1.
    pub island_start: Vec<u32>,
    /// Groups of selected faces with the same edges (duplicates), each
    /// increasing, groups by their first face. Each of these faces is an
    /// island of its own.
    pub duplicates: Vec<Vec<u32>>,
}

impl FaceIslands {
    pub fn len(&self) -> usize {
        self.island_start.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn island(&self, i: usize) -> &[u32] {
        &self.faces[self.island_start[i] as usize..self.island_start[i + 1] as usize]
    }
}

fn mismatch(msg: String) -> MeshError {
    MeshError::ShapeMismatch(msg)
}

/// Islands of the faces with `selected[f]`.
///
/// * `face_start`: corner offsets, face `f` owns corners `face_start[f]..face_start[f + 1]`
///   (length faces + 1, starting at 0, ending at `corner_edge.len()`).
/// * `corner_edge`: the edge of every corner (the edge from the corner's vertex to the next).
/// * `seam`: per edge, length `edge_count`; empty for no seams.
/// * `selected`: per face; empty selects every face.
pub fn face_islands(
    face_start: &[u32],
    corner_edge: &[u32],
    edge_count: usize,
    selected: &[bool],
    seam: &[bool],
) -> Result<FaceIslands, MeshError> {
    let face_count = face_start.len().saturating_sub(1);
    if face_start.first().copied().unwrap_or(0) != 0 {
        return Err(mismatch(format!("face_start must begin at 0, got {}", face_start[0])));
    }
    if face_start.last().copied().unwrap_or(0) as usize != corner_edge.len() {
        return Err(mismatch(format!(
            "face_start ends at {} but there are {} corners",
            face_start.last().copied().unwrap_or(0),
            corner_edge.len()
        )));
    }
    if let Some(f) = face_start.windows(2).position(|w| w[1] < w[0]) {
        return Err(mismatch(format!("face {f} has a negative corner count ({} to {})", face_start[f], face_start[f + 1])));
    }
    if !selected.is_empty() && selected.len() != face_count {
        return Err(mismatch(format!("{} selection flags for {face_count} faces", selected.len())));
    }
    if !seam.is_empty() && seam.len() != edge_count {
        return Err(mismatch(format!("{} seam flags for {edge_count} edges", seam.len())));
    }
    if let Some(c) = corner_edge.iter().position(|&e| e as usize >= edge_count) {
        return Err(mismatch(format!("corner {c} uses edge {}, but there are only {edge_count} edges", corner_edge[c])));
    }
    let is_selected = |f: usize| selected.is_empty() || selected[f];
    let corners = |f: usize| face_start[f] as usize..face_start[f + 1] as usize;

    // Selected corners per edge, saturating at 3: only "exactly two" matters.
    let mut uses = vec![0u8; edge_count];
    for f in (0..face_count).filter(|&f| is_selected(f)) {
        for &e in &corner_edge[corners(f)] {
            let u = &mut uses[e as usize];
            *u = (*u + 1).min(3);
        }
    }
    // The face across every joining corner: the two corners of a joining edge
    // are paired as the second one is met.
    let mut across = vec![NONE; corner_edge.len()];
    // (corner, face) of the first joining corner met on each edge.
    let mut pending = vec![[NONE, NONE]; edge_count];
    for f in (0..face_count).filter(|&f| is_selected(f)) {
        for c in corners(f) {
            let e = corner_edge[c] as usize;
            if uses[e] != 2 || (!seam.is_empty() && seam[e]) {
                continue;
            }
            let [first, first_face] = pending[e];
            if first == NONE {
                pending[e] = [c as u32, f as u32];
            } else {
                across[c] = first_face;
                across[first as usize] = f as u32;
            }
        }
    }
    drop(pending);
    // A duplicate's edges are all used by its copy: each has a third user, or
    // is a seam, or joins the copy. A face with none of these is no duplicate,
    // so only the few others are compared (non-manifold, seam-side, paired).
    let candidate = |f: usize| {
        let cs = corners(f);
        is_selected(f) && !cs.is_empty() && {
            let first = across[cs.start];
            cs.clone().any(|c| {
                let e = corner_edge[c] as usize;
                uses[e] >= 3 || (!seam.is_empty() && seam[e])
            }) || (first != NONE && cs.clone().all(|c| across[c] == first))
        }
    };
    let duplicates = duplicate_faces(face_start, corner_edge, &candidate);
    drop(uses);
    for &f in duplicates.iter().flatten() {
        for c in corners(f as usize) {
            across[c] = NONE;
        }
    }
    let mut seen = vec![false; face_count];
    let mut out = FaceIslands { faces: Vec::new(), island_start: vec![0], duplicates };
    let mut stack = Vec::new();
    for f0 in 0..face_count {
        if !is_selected(f0) || seen[f0] {
            continue;
        }
        seen[f0] = true;
        stack.push(f0 as u32);
        while let Some(f) = stack.pop() {
            out.faces.push(f);
            for &g in &across[corners(f as usize)] {
                if g != NONE && !seen[g as usize] {
                    seen[g as usize] = true;
                    stack.push(g);
                }
            }
        }
        out.island_start.push(out.faces.len() as u32);
    }
    Ok(out)
}

/// Groups of faces among `is_candidate` that use the same set of edges.
///
/// Candidates are grouped by (corner count, smallest edge, largest edge, sum
/// of edges) with no allocation per face, then compared edge by edge: real
/// meshes have few candidates, so this costs one sort of fixed-size keys.
fn duplicate_faces(face_start: &[u32], corner_edge: &[u32], is_candidate: &dyn Fn(usize) -> bool) -> Vec<Vec<u32>> {
    let face_count = face_start.len().saturating_sub(1);
    let edges = |f: usize| &corner_edge[face_start[f] as usize..face_start[f + 1] as usize];
    let mut keys: Vec<(u32, u32, u32, u64, u32)> = (0..face_count)
        .filter(|&f| !edges(f).is_empty() && is_candidate(f))
        .map(|f| {
            let e = edges(f);
            let (lo, hi) = e.iter().fold((u32::MAX, 0), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            (e.len() as u32, lo, hi, e.iter().map(|&x| x as u64).sum(), f as u32)
        })
        .collect();
    keys.sort_unstable();
    let mut groups: Vec<Vec<u32>> = Vec::new();
    let sorted = |f: u32| {
        let mut e = edges(f as usize).to_vec();
        e.sort_unstable();
        e
    };
    let mut s = 0;
    while s < keys.len() {
        let mut e = s + 1;
        let key = |k: &(u32, u32, u32, u64, u32)| (k.0, k.1, k.2, k.3);
        while e < keys.len() && key(&keys[e]) == key(&keys[s]) {
            e += 1;
        }
        if e - s > 1 {
            // Exact comparison within the candidate group (usually of two).
            let mut members: Vec<(Vec<u32>, u32)> = keys[s..e].iter().map(|k| (sorted(k.4), k.4)).collect();
            members.sort_unstable();
            let mut a = 0;
            while a < members.len() {
                let mut b = a + 1;
                while b < members.len() && members[b].0 == members[a].0 {
                    b += 1;
                }
                if b - a > 1 {
                    let mut group: Vec<u32> = members[a..b].iter().map(|m| m.1).collect();
                    group.sort_unstable();
                    groups.push(group);
                }
                a = b;
            }
        }
        s = e;
    }
    groups.sort_unstable_by_key(|g| g[0]);
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of `n` quads: quad i has corners 4i..4i+4, edges numbered so
    /// that quad i and i+1 share edge 3i+2 (its right side).
    fn strip(n: usize) -> (Vec<u32>, Vec<u32>, usize) {
        let face_start: Vec<u32> = (0..=n as u32).map(|i| 4 * i).collect();
        let mut corner_edge = Vec::new();
        for i in 0..n as u32 {
            let left = if i == 0 { 0 } else { 3 * (i - 1) + 2 };
            corner_edge.extend([3 * i + 1, 3 * i + 2, 3 * i + 3, left]);
        }
        let edges = 3 * n + 1;
        (face_start, corner_edge, edges)
    }

    #[test]
    fn strip_is_one_island_in_walk_order() {
        let (fs, ce, ne) = strip(4);
        let r = face_islands(&fs, &ce, ne, &[], &[]).unwrap();
        assert_eq!(r.len(), 1);
        assert_eq!(r.island(0), &[0, 1, 2, 3]);
    }

    #[test]
    #[allow(clippy::identity_op)] // `3 * quad + edge`, written out for quad 1
    fn seams_and_selection_split() {
        let (fs, ce, ne) = strip(5);
        let mut seam = vec![false; ne];
        seam[3 * 1 + 2] = true; // between quads 1 and 2
        let selected = [true, true, true, false, true];
        let r = face_islands(&fs, &ce, ne, &selected, &seam).unwrap();
        assert_eq!(r.island_start, vec![0, 2, 3, 4]);
        assert_eq!(r.faces, vec![0, 1, 2, 4]);
    }

    #[test]
    fn depth_first_order_pushes_neighbours_in_corner_order() {
        // A centre quad 0 with neighbours 1 (edge 0), 2 (edge 1), 3 (edge 2) as triangles.
        let face_start = vec![0, 4, 7, 10, 13];
        let corner_edge = vec![0, 1, 2, 3, 0, 4, 5, 1, 6, 7, 2, 8, 9];
        let r = face_islands(&face_start, &corner_edge, 10, &[], &[]).unwrap();
        // Pushed 1, 2, 3 from face 0: popped last first.
        assert_eq!(r.faces, vec![0, 3, 2, 1]);
    }

    #[test]
    fn non_manifold_edge_splits() {
        // Three triangles on edge 0.
        let face_start = vec![0, 3, 6, 9];
        let corner_edge = vec![0, 1, 2, 0, 3, 4, 0, 5, 6];
        let r = face_islands(&face_start, &corner_edge, 7, &[], &[]).unwrap();
        assert_eq!(r.len(), 3);
        // With one of them unselected the other two join.
        let r = face_islands(&face_start, &corner_edge, 7, &[true, false, true], &[]).unwrap();
        assert_eq!(r.faces, vec![0, 2]);
        assert_eq!(r.island_start, vec![0, 2]);
    }

    #[test]
    fn duplicate_faces_are_islands_of_their_own() {
        // Triangles 0 = (e0, e1, e2), 1 = (e2, e3, e4) sharing e2; face 2 repeats 0 (edges in
        // another order, as the reversed face has them); face 3 repeats 1 but is not selected.
        let face_start = vec![0, 3, 6, 9, 12];
        let corner_edge = vec![0, 1, 2, 2, 3, 4, 2, 1, 0, 4, 3, 2];
        let r = face_islands(&face_start, &corner_edge, 5, &[], &[]).unwrap();
        assert_eq!(r.duplicates, vec![vec![0, 2], vec![1, 3]]);
        assert_eq!(r.len(), 4);
        let r = face_islands(&face_start, &corner_edge, 5, &[true, true, true, false], &[]).unwrap();
        assert_eq!(r.duplicates, vec![vec![0, 2]]);
        // Face 1 alone (its copy unselected) keeps edge 2 to itself and the copies of 0.
        assert_eq!(r.island_start, vec![0, 1, 2, 3]);
        assert_eq!(r.faces, vec![0, 1, 2]);
        // Without its copies, face 1 joins face 0 as before.
        let r = face_islands(&face_start, &corner_edge, 5, &[true, true, false, false], &[]).unwrap();
        assert!(r.duplicates.is_empty());
        assert_eq!(r.island_start, vec![0, 2]);
    }

    #[test]
    fn bad_input_is_an_error() {
        let (fs, ce, ne) = strip(2);
        assert!(face_islands(&fs, &ce, ne - 1, &[], &[]).is_err());
        assert!(face_islands(&fs[..2], &ce, ne, &[], &[]).is_err());
        assert!(face_islands(&fs, &ce, ne, &[true], &[]).is_err());
        assert!(face_islands(&[1, 8], &ce, ne, &[], &[]).is_err());
        assert_eq!(face_islands(&[0], &[], 0, &[], &[]).unwrap().len(), 0);
    }
}
