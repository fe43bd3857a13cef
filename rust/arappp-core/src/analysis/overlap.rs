//! Global injectivity of ANY per-corner UV map: which UV islands cross
//! themselves.
//!
//! A flip-free map of a disk is one-to-one exactly when the image of its
//! boundary is a simple closed curve (the boundary-correspondence argument
//! behind Tutte's and Floater's theorems), so "the island's UV boundary crosses
//! itself" is the test for "two places of the surface get the same texels"
//! that no flip count shows. It is checked here for every UV island of a map,
//! whoever made it (ARAP++, Blender's unwraps, xatlas).
//!
//! * [`uv_islands`] — faces joined across every edge whose UVs agree on both
//!   sides, the islands `bpy.ops.uv.seams_from_islands` separates.
//! * [`overlaps`] — per island, the crossings of its UV boundary.
//!
//! Overlap *between* two islands is not counted: moving islands apart is the
//! packer's job (`bpy.ops.uv.pack_islands`), not the unwrap's.

use crate::error::MeshError;
use rayon::prelude::*;
use std::collections::HashMap;

/// Two corner UVs closer than this fraction of the map's bounding-box
/// diagonal are the same point. Blender stores UVs as float32 (relative
/// precision ~6e-8), so two corners welded in Blender may differ in their last
/// bits after a round trip; 1e-6 of the diagonal is far below a texel of any
/// practical texture and far above that noise.
pub const UV_WELD_RELATIVE: f64 = 1e-6;

/// UV islands of a per-corner map.
#[derive(Debug, Clone, PartialEq)]
pub struct UvIslands {
    /// (F,) island id of every face, numbered by first face.
    pub face_island: Vec<u32>,
    /// Number of islands.
    pub count: usize,
}

/// One island whose UV boundary crosses itself.
#[derive(Debug, Clone, PartialEq)]
pub struct IslandOverlap {
    /// Its id in [`UvIslands::face_island`].
    pub island: usize,
    /// Pairs of its boundary edges that cross.
    pub crossings: usize,
    /// The first crossing pair found, as mesh edges (vertex id pairs), so a
    /// user can be pointed at the place.
    pub example_edges: [[u32; 2]; 2],
}

/// Which UV islands of a map overlap themselves.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlaps {
    /// The islands of the map.
    pub islands: UvIslands,
    /// The islands whose boundary crosses itself, by island id.
    pub overlapping: Vec<IslandOverlap>,
    /// The map's seams: mesh edges of exactly two faces whose UVs disagree
    /// across them, as vertex pairs (smaller id first), sorted.
    pub seams: Vec<[u32; 2]>,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

/// Tolerance for "the same UV point" on this map.
fn weld_tolerance(corner_uv: &[[[f64; 2]; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in corner_uv.iter().flatten().filter(|p| p[0].is_finite() && p[1].is_finite()) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt();
    if diag.is_finite() {
        diag * UV_WELD_RELATIVE
    } else {
        0.0
    }
}

#[inline]
fn same_point(p: [f64; 2], q: [f64; 2], tol: f64) -> bool {
    (p[0] - q[0]).abs() <= tol && (p[1] - q[1]).abs() <= tol
}

/// Half-edges of `faces` grouped by undirected mesh edge: for each half-edge
/// (face, corner c, running from corner c to c+1), the other half-edges on
/// the same two vertices. Returned as the half-edges sorted by edge key, with
/// the run boundaries.
fn edge_groups(faces: &[[u32; 3]]) -> (Vec<(u64, u32)>, Vec<usize>) {
    let mut keyed: Vec<(u64, u32)> = faces
        .iter()
        .enumerate()
        .flat_map(|(f, face)| {
            (0..3).map(move |c| {
                let (a, b) = (face[c], face[(c + 1) % 3]);
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                (key, (f * 3 + c) as u32)
            })
        })
        .collect();
    keyed.par_sort_unstable();
    let mut starts = vec![0];
    for i in 1..keyed.len() {
        if keyed[i].0 != keyed[i - 1].0 {
            starts.push(i);
        }
    }
    starts.push(keyed.len());
    (keyed, starts)
}

/// UV endpoints of half-edge `h` (face h/3, from corner h%3 to the next).
#[inline]
fn half_edge_uv(corner_uv: &[[[f64; 2]; 3]], h: u32) -> ([f64; 2], [f64; 2]) {
    let (f, c) = ((h / 3) as usize, (h % 3) as usize);
    (corner_uv[f][c], corner_uv[f][(c + 1) % 3])
}

/// True when half-edges `h` and `k` of the same mesh edge carry the same UVs
/// at both ends (they run in opposite directions on a consistently oriented
/// mesh, in the same direction on a mirrored pair).
fn uv_continuous(faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]], h: u32, k: u32, tol: f64) -> bool {
    let vertex = |h: u32| faces[(h / 3) as usize][(h % 3) as usize];
    let (hp, hq) = half_edge_uv(corner_uv, h);
    let (kp, kq) = half_edge_uv(corner_uv, k);
    if vertex(h) == vertex(k) {
        same_point(hp, kp, tol) && same_point(hq, kq, tol)
    } else {
        same_point(hp, kq, tol) && same_point(hq, kp, tol)
    }
}

fn check_input(faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]]) -> Result<(), MeshError> {
    if corner_uv.len() != faces.len() {
        return Err(MeshError::ShapeMismatch(format!("{} faces but {} UV triangles", faces.len(), corner_uv.len())));
    }
    Ok(())
}

/// Islands of per-corner UVs `corner_uv` (F×3×2) of `faces` (F×3): two faces
/// are in one island when they share a mesh edge used by exactly those two
/// faces whose UVs agree at both ends (within [`UV_WELD_RELATIVE`] of the map's
/// size). An edge of three or more faces joins nothing.
pub fn uv_islands(faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]]) -> Result<UvIslands, MeshError> {
    check_input(faces, corner_uv)?;
    let (islands, _, _) = islands_and_boundary(faces, corner_uv);
    Ok(islands)
}

/// The islands, for every half-edge whether it lies on its island's UV
/// boundary (is joined to no other half-edge), and the seams.
fn islands_and_boundary(faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]]) -> (UvIslands, Vec<bool>, Vec<[u32; 2]>) {
    let tol = weld_tolerance(corner_uv);
    let (keyed, starts) = edge_groups(faces);
    let mut parent: Vec<u32> = (0..faces.len() as u32).collect();
    let mut on_boundary = vec![true; faces.len() * 3];
    let mut seams = Vec::new();
    for w in starts.windows(2) {
        if w[1] - w[0] != 2 {
            continue;
        }
        let (h, k) = (keyed[w[0]].1, keyed[w[0] + 1].1);
        if h / 3 == k / 3 {
            continue;
        }
        if !uv_continuous(faces, corner_uv, h, k, tol) {
            let key = keyed[w[0]].0;
            seams.push([(key >> 32) as u32, key as u32]);
        } else {
            on_boundary[h as usize] = false;
            on_boundary[k as usize] = false;
            let (a, b) = (find(&mut parent, h / 3), find(&mut parent, k / 3));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    let mut label = vec![u32::MAX; faces.len()];
    let mut face_island = vec![0u32; faces.len()];
    let mut count = 0u32;
    for f in 0..faces.len() {
        let root = find(&mut parent, f as u32) as usize;
        if label[root] == u32::MAX {
            label[root] = count;
            count += 1;
        }
        face_island[f] = label[root];
    }
    (UvIslands { face_island, count: count as usize }, on_boundary, seams)
}

/// Twice the signed area of (a, b, c).
#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether segments pq and rs cross at a point interior to both. Segments
/// that only touch (an endpoint on the other segment) or share an endpoint
/// do not count: consecutive boundary edges share one, and a touch has no
/// area of overlap.
#[inline]
fn segments_cross(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (o1, o2) = (orient(p, q, r), orient(p, q, s));
    let (o3, o4) = (orient(r, s, p), orient(r, s, q));
    (o1 > 0.0 && o2 < 0.0 || o1 < 0.0 && o2 > 0.0) && (o3 > 0.0 && o4 < 0.0 || o3 < 0.0 && o4 > 0.0)
}

/// Whether collinear segments pq and rs overlap along a piece of positive
/// length: a boundary folded back onto itself.
fn segments_fold(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    if orient(p, q, r) != 0.0 || orient(p, q, s) != 0.0 {
        return false;
    }
    let axis = if (q[0] - p[0]).abs() >= (q[1] - p[1]).abs() { 0 } else { 1 };
    let (a0, a1) = (p[axis].min(q[axis]), p[axis].max(q[axis]));
    let (b0, b1) = (r[axis].min(s[axis]), r[axis].max(s[axis]));
    a0.max(b0) < a1.min(b1)
}

/// Crossings among one island's boundary segments `segments` (UV endpoints
/// and the mesh edge each comes from): the count and the first pair found.
pub(crate) fn boundary_crossings(segments: &[([f64; 2], [f64; 2], [u32; 2])]) -> (usize, Option<[[u32; 2]; 2]>) {
    let n = segments.len();
    if n < 4 {
        return (0, None);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut total_length = 0.0;
    for (p, q, _) in segments {
        if !(p.iter().chain(q).all(|x| x.is_finite())) {
            return (0, None);
        }
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]).min(q[k]);
            hi[k] = hi[k].max(p[k]).max(q[k]);
        }
        total_length += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
    }
    // Cells about two mean segment lengths wide: a segment then touches a few
    // cells and a cell holds a few segments, so the test is near-linear. The
    // grid is capped at 4n cells per side so a stray long segment cannot make
    // it huge.
    let cell = (2.0 * total_length / n as f64).max(f64::MIN_POSITIVE);
    let cap = (4 * n) as f64;
    let dims = [0, 1].map(|k| (((hi[k] - lo[k]) / cell).floor() + 1.0).clamp(1.0, cap) as usize);
    let cell_of = |x: f64, k: usize| ((((x - lo[k]) / (hi[k] - lo[k]).max(f64::MIN_POSITIVE)) * dims[k] as f64) as usize).min(dims[k] - 1);
    let bbox_cells = |(p, q, _): &([f64; 2], [f64; 2], [u32; 2])| {
        let c0 = [0, 1].map(|k| cell_of(p[k].min(q[k]), k));
        let c1 = [0, 1].map(|k| cell_of(p[k].max(q[k]), k));
        (c0, c1)
    };
    let mut grid: HashMap<(usize, usize), Vec<u32>> = HashMap::new();
    for (i, seg) in segments.iter().enumerate() {
        let (c0, c1) = bbox_cells(seg);
        for x in c0[0]..=c1[0] {
            for y in c0[1]..=c1[1] {
                grid.entry((x, y)).or_default().push(i as u32);
            }
        }
    }
    // Visit cells in a fixed order so the example pair is reproducible.
    let mut cells: Vec<_> = grid.into_iter().collect();
    cells.sort_unstable_by_key(|(key, _)| *key);
    let mut crossings = 0;
    let mut example = None;
    for ((x, y), members) in &cells {
        for (a, &i) in members.iter().enumerate() {
            for &j in &members[a + 1..] {
                let (si, sj) = (&segments[i as usize], &segments[j as usize]);
                // Count each pair once: in the first cell both bounding boxes share.
                let (ci0, _) = bbox_cells(si);
                let (cj0, _) = bbox_cells(sj);
                if (ci0[0].max(cj0[0]), ci0[1].max(cj0[1])) != (*x, *y) {
                    continue;
                }
                let (p, q, ei) = *si;
                let (r, s, ej) = *sj;
                if segments_cross(p, q, r, s) || segments_fold(p, q, r, s) {
                    crossings += 1;
                    example.get_or_insert([ei, ej]);
                }
            }
        }
    }
    (crossings, example)
}

/// Which UV islands of per-corner UVs `corner_uv` (F×3×2) of `faces` (F×3)
/// cross themselves: an island overlaps when two of its UV boundary edges
/// cross at a point interior to both, or lie on one line over a piece of
/// positive length. Islands are those of [`uv_islands`]; islands are checked
/// in parallel, and the result does not depend on thread scheduling.
pub fn overlaps(faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]]) -> Result<Overlaps, MeshError> {
    check_input(faces, corner_uv)?;
    let (islands, on_boundary, seams) = islands_and_boundary(faces, corner_uv);
    let mut segments: Vec<Vec<([f64; 2], [f64; 2], [u32; 2])>> = vec![Vec::new(); islands.count];
    for (h, _) in on_boundary.iter().enumerate().filter(|(_, &b)| b) {
        let (f, c) = (h / 3, h % 3);
        let (p, q) = half_edge_uv(corner_uv, h as u32);
        let edge = [faces[f][c], faces[f][(c + 1) % 3]];
        segments[islands.face_island[f] as usize].push((p, q, edge));
    }
    let overlapping = segments
        .par_iter()
        .enumerate()
        .filter_map(|(island, segs)| match boundary_crossings(segs) {
            (0, _) => None,
            (crossings, example) => Some(IslandOverlap { island, crossings, example_edges: example.unwrap_or_default() }),
        })
        .collect();
    Ok(Overlaps { islands, overlapping, seams })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n×n grid of squares, two triangles each, on [0, 1]², UVs = positions.
    fn grid(n: usize) -> (Vec<[u32; 3]>, Vec<[[f64; 2]; 3]>) {
        let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
        let at = |v: u32| [(v as usize % (n + 1)) as f64 / n as f64, (v as usize / (n + 1)) as f64 / n as f64];
        let mut faces = Vec::new();
        for i in 0..n {
            for j in 0..n {
                faces.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            }
        }
        let uv = faces.iter().map(|f| f.map(at)).collect();
        (faces, uv)
    }

    #[test]
    fn a_plane_grid_is_one_island_without_overlap() {
        let (faces, uv) = grid(6);
        let o = overlaps(&faces, &uv).unwrap();
        assert_eq!(o.islands.count, 1);
        assert!(o.overlapping.is_empty());
    }

    #[test]
    fn a_discontinuous_edge_splits_islands() {
        let (faces, mut uv) = grid(4);
        // Move the right half (faces with every corner at x >= 0.5) by +2 in u.
        for t in uv.iter_mut() {
            if t.iter().all(|p| p[0] >= 0.5) {
                for p in t.iter_mut() {
                    p[0] += 2.0;
                }
            }
        }
        let o = overlaps(&faces, &uv).unwrap();
        assert_eq!(o.islands.count, 2);
        assert!(o.overlapping.is_empty(), "two islands far apart do not overlap");
        // The column x = 0.5 of the 4×4 grid: four edges between the halves.
        assert_eq!(o.seams.len(), 4);
    }

    #[test]
    fn an_island_folded_over_itself_overlaps() {
        // A strip of 10 squares bent in UV so its far end lies across its start:
        // the boundary must cross itself.
        let n = 10usize;
        let mut faces = Vec::new();
        let id = |i: usize, j: usize| (i * (n + 1) + j) as u32; // i in {0,1}: bottom/top row
        for j in 0..n {
            faces.push([id(0, j), id(0, j + 1), id(1, j + 1)]);
            faces.push([id(0, j), id(1, j + 1), id(1, j)]);
        }
        // Vertices on a spiral-like arc of 1.55 turns, inner and outer radius:
        // the second turn's samples fall between the first turn's, so chords cross.
        let at = |v: u32| {
            let (i, j) = (v as usize / (n + 1), v as usize % (n + 1));
            let t = j as f64 / n as f64 * 1.55 * std::f64::consts::TAU;
            let r = if i == 0 { 1.0 } else { 1.5 };
            [r * t.cos(), r * t.sin()]
        };
        let uv: Vec<[[f64; 2]; 3]> = faces.iter().map(|f| f.map(at)).collect();
        let o = overlaps(&faces, &uv).unwrap();
        assert_eq!(o.islands.count, 1);
        assert_eq!(o.overlapping.len(), 1);
        assert!(o.overlapping[0].crossings >= 1);
    }

    #[test]
    fn mismatched_shapes_are_an_error() {
        let (faces, uv) = grid(2);
        assert!(matches!(overlaps(&faces, &uv[1..]), Err(MeshError::ShapeMismatch(_))));
    }
}
