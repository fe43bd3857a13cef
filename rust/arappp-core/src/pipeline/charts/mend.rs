//! Mending an automatically cut island whose map lands on itself: split it further until no chart's UV
//! boundary crosses itself.

use crate::analysis::overlap::overlaps;
use crate::error::MeshError;
use crate::global::system::Pin;
use crate::mesh::geometry::{length3, sub3};
use crate::methods::run::Timings;
use crate::pipeline::charts::layout::{match_surface_area, shelve};
use crate::pipeline::charts::split::{face_frames, face_neighbours, split_by_normals, Groups};
use crate::pipeline::charts::trial::{border_seams, edge_key, solve_charts};
use crate::pipeline::options::Options;
use crate::pipeline::unwrap::IslandReport;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};

/// Most splits spent on one automatically cut island whose map overlaps
/// itself; what is still overlapping after them is returned as it is (and
/// reported by the overlap count).
pub(super) const MEND_SPLITS: usize = 8;

/// Two boundary edges (input vertex ids) of one island's map that cross, if
/// its UV boundary crosses itself.
pub(super) fn island_crossing(report: &IslandReport, faces: &[[u32; 3]], uv: &[[[f64; 2]; 3]]) -> Option<[[u32; 2]; 2]> {
    let chart_faces: Vec<[u32; 3]> = report.faces.iter().map(|&f| faces[f as usize]).collect();
    let chart_uv: Vec<[[f64; 2]; 3]> = report.faces.iter().map(|&f| uv[f as usize]).collect();
    overlaps(&chart_faces, &chart_uv).ok().and_then(|o| o.overlapping.first().map(|x| x.example_edges))
}

pub(super) fn island_overlaps(report: &IslandReport, faces: &[[u32; 3]], uv: &[[[f64; 2]; 3]]) -> bool {
    island_crossing(report, faces, uv).is_some()
}

/// Splits a connected chart in two between two seed faces: every face joins
/// the seed nearer to it over the chart's faces (centroid to centroid), so
/// both halves are connected and the border runs half-way between the seeds.
/// A face takes the rest of its group along. Returns the faces of the half
/// around `b` (empty if the seeds are in one group).
#[allow(clippy::too_many_arguments)] // private, one caller
pub(super) fn split_between(
    chart: &[u32],
    a: u32,
    b: u32,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    neighbours: &[[Option<u32>; 3]],
    label: &[u32],
    groups: &Groups,
) -> Vec<u32> {
    if groups.group[a as usize] == groups.group[b as usize] {
        return Vec::new();
    }
    let own = label[a as usize];
    let centroid = |f: u32| {
        let [p, q, r] = faces[f as usize].map(|v| positions[v as usize]);
        [(p[0] + q[0] + r[0]) / 3.0, (p[1] + q[1] + r[1]) / 3.0, (p[2] + q[2] + r[2]) / 3.0]
    };
    let mut region: HashMap<u32, (f64, u8)> = HashMap::with_capacity(chart.len());
    // Distances compared as integers (bits of a non-negative f64): ties
    // break by face id, so the split does not depend on hashing.
    let mut heap: BinaryHeap<Reverse<(u64, u32, u8)>> = BinaryHeap::new();
    heap.push(Reverse((0, a, 0)));
    heap.push(Reverse((0, b, 1)));
    while let Some(Reverse((d, f, r))) = heap.pop() {
        if region.contains_key(&f) {
            continue;
        }
        let d = f64::from_bits(d);
        let members: Vec<u32> = groups.members(f).iter().copied().filter(|&m| label[m as usize] == own).collect();
        for &m in &members {
            region.insert(m, (d, r));
        }
        for &m in &members {
            for g in neighbours[m as usize].iter().flatten() {
                if label[*g as usize] == own && !region.contains_key(g) {
                    let step = length3(sub3(centroid(*g), centroid(m)));
                    heap.push(Reverse(((d + step).to_bits(), *g, r)));
                }
            }
        }
    }
    chart.iter().copied().filter(|f| region.get(f).is_some_and(|x| x.1 == 1)).collect()
}

/// The face of `chart` (the smallest id) that has the edge `e`.
pub(super) fn face_with_edge(chart: &[u32], faces: &[[u32; 3]], e: [u32; 2]) -> Option<u32> {
    chart.iter().copied().filter(|&f| faces[f as usize].contains(&e[0]) && faces[f as usize].contains(&e[1])).min()
}

/// Extends the automatic cut of every island in `islands` whose map in
/// `corner_uv` overlaps itself: the island is split in two along its normals
/// (as Auto Seams splits a chart) and both parts are unwrapped again with
/// `options`, a part that still overlaps is split again, at most
/// [`MEND_SPLITS`] times per island. The parts replace the island in the
/// returned reports (ordered by first face), each scaled to its surface area
/// and, unless one is pinned, laid out beside the others; the borders between
/// them and the first cut are added to their `auto_seams`. Islands that do not overlap are returned untouched.
/// Faces with the same `face_group` id (the polygon of each triangle) stay in one part.
#[allow(clippy::too_many_arguments)] // crate-private, one caller
pub(crate) fn mend_overlaps(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
    face_group: Option<&[u32]>,
    corner_uv: &mut [[[f64; 2]; 3]],
    islands: Vec<IslandReport>,
) -> Result<Vec<IslandReport>, MeshError> {
    let cut = |r: &IslandReport| r.error.is_none() && !r.auto_seams.is_empty();
    if !islands.iter().any(|r| cut(r) && island_overlaps(r, faces, corner_uv)) {
        return Ok(islands);
    }
    let groups = Groups::new(face_group, faces.len())?;
    let (normals, areas) = face_frames(positions, faces);
    let user: HashSet<(u32, u32)> = seams.iter().map(|s| edge_key(s[0], s[1])).collect();
    let mut out = Vec::with_capacity(islands.len());
    for report in islands {
        if !(cut(&report) && island_overlaps(&report, faces, corner_uv)) {
            out.push(report);
            continue;
        }
        // Faces outside the island carry a label of their own, so its
        // parts' borders are the only new seams.
        let mut label = vec![u32::MAX; faces.len()];
        for &f in &report.faces {
            label[f as usize] = 0;
        }
        let mut next_label = 1u32;
        let original_faces = report.faces.clone();
        // The automatic cut stays: it is extended, not replaced (without it a
        // part holding a leg would have to flatten the leg uncut).
        let original_cut: HashSet<(u32, u32)> = report.auto_seams.iter().map(|s| edge_key(s[0], s[1])).collect();
        let mut kept_seams: Vec<[u32; 2]> = seams.to_vec();
        kept_seams.extend(report.auto_seams.iter().copied());
        // Parts grow over the cut disk, not across its cut, so each part is
        // one piece of the disk (no sliver cut off between cut and border).
        let neighbours = face_neighbours(faces, &user.union(&original_cut).copied().collect());
        // Solved parts that still overlap, each to be split again.
        let mut queue: Vec<IslandReport> = vec![report];
        let mut parts: Vec<IslandReport> = Vec::new();
        let mut uv = corner_uv.to_vec();
        let mut splits = 0;
        // The solves of the maps that overlapped and were split: their work is
        // the mending's cost, so it stays in the island's stage times.
        let mut discarded = Timings::default();
        while let Some(part) = queue.pop() {
            let second = if splits >= MEND_SPLITS {
                Vec::new()
            } else {
                // Split between the two places that land on each other, so
                // that they fall into different charts; by normals if that
                // cannot tell them apart.
                let at = island_crossing(&part, faces, &uv)
                    .and_then(|[e, g]| Some((face_with_edge(&part.faces, faces, e)?, face_with_edge(&part.faces, faces, g)?)));
                let between =
                    at.map(|(a, b)| split_between(&part.faces, a, b, positions, faces, &neighbours, &label, &groups)).unwrap_or_default();
                if between.is_empty() {
                    split_by_normals(&part.faces, &normals, &areas, &neighbours, &label, &groups)
                } else {
                    between
                }
            };
            if second.is_empty() {
                // Out of tries, or a part of one face: kept as it is, still overlapping.
                parts.push(part);
                continue;
            }
            splits += 1;
            discarded.add(&part.timings);
            for &f in &second {
                label[f as usize] = next_label;
            }
            next_label += 1;
            let seams = border_seams(faces, &label, &kept_seams);
            for piece in solve_charts(positions, faces, &part.faces, &seams, pins, options, &mut uv, &mut Vec::new(), face_group)? {
                if piece.error.is_none() && island_overlaps(&piece, faces, &uv) {
                    for &f in &piece.faces {
                        label[f as usize] = next_label;
                    }
                    next_label += 1;
                    queue.push(piece);
                } else {
                    parts.push(piece);
                }
            }
        }
        if splits == 0 {
            out.extend(parts);
            continue;
        }
        for piece in parts.iter().filter(|r| r.error.is_none() && r.pins == 0) {
            match_surface_area(positions, faces, &piece.faces, &mut uv);
        }
        let judged: Vec<(IslandReport, bool)> = parts.into_iter().map(|r| (r, true)).collect();
        // Parts stay where their pins put them, and then so do the others: laid
        // out beside pins far from the origin, they would lose their precision
        // (the packer lays the charts out in any case).
        if judged.iter().all(|(r, _)| r.pins == 0) {
            shelve(&judged, &mut uv);
        }
        // Scaled and laid out since their solve: their crossings are counted on the final map.
        let mut parts: Vec<IslandReport> = judged.into_iter().map(|(r, _)| IslandReport { overlaps: None, ..r }).collect();
        if let Some(piece) = parts.first_mut() {
            piece.timings.add(&discarded);
        }
        // The borders between parts and the island's first cut, each given
        // to the part of the first face that has it, so that no seam is
        // counted twice.
        let mut part_of = vec![u32::MAX; faces.len()];
        for (k, piece) in parts.iter().enumerate() {
            for &f in &piece.faces {
                part_of[f as usize] = k as u32;
            }
        }
        let mut first: HashMap<(u32, u32), u32> = HashMap::new();
        let mut island_faces = original_faces;
        island_faces.sort_unstable();
        for &f in &island_faces {
            let face = faces[f as usize];
            for c in 0..3 {
                let key = edge_key(face[c], face[(c + 1) % 3]);
                match first.get(&key) {
                    Some(&g) if (part_of[g as usize] != part_of[f as usize] || original_cut.contains(&key)) && !user.contains(&key) => {
                        let piece = &mut parts[part_of[g as usize] as usize];
                        piece.auto_seams.push([key.0, key.1]);
                        piece.auto_seam_length += length3(sub3(positions[key.0 as usize], positions[key.1 as usize]));
                    }
                    Some(_) => {}
                    None => {
                        first.insert(key, f);
                    }
                }
            }
        }
        for piece in &parts {
            for &f in &piece.faces {
                corner_uv[f as usize] = if piece.error.is_none() { uv[f as usize] } else { [[0.0; 2]; 3] };
            }
        }
        out.extend(parts);
    }
    out.sort_by_key(|r| r.faces[0]);
    Ok(out)
}
