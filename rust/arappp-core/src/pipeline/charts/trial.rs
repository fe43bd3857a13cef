//! One trial of the search: a set of charts solved as one sub-mesh whose chart borders are seams.

use crate::error::MeshError;
use crate::global::system::Pin;
use crate::pipeline::options::Options;
use crate::pipeline::unwrap::{unwrap_unmended, IslandReport};
use std::collections::{HashMap, HashSet};

#[inline]
pub(super) fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Unwraps the faces `active` (input ids) as charts: one core [`unwrap`] of
/// that sub-mesh with every chart border as a seam. Returns, per chart, its
/// report (faces in input ids) and its UVs in input face order (`uv[f]` set
/// for its faces). `face_group` (input ids) keeps automatic cuts out of polygons.
#[allow(clippy::too_many_arguments)] // private, called from three places; a struct would only rename them
pub(super) fn solve_charts(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    active: &[u32],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
    uv: &mut [[[f64; 2]; 3]],
    duplicates: &mut Vec<Vec<u32>>,
    face_group: Option<&[u32]>,
) -> Result<Vec<IslandReport>, MeshError> {
    let sub_faces: Vec<[u32; 3]> = active.iter().map(|&f| faces[f as usize]).collect();
    let sub_groups: Option<Vec<u32>> = face_group.map(|g| active.iter().map(|&f| g[f as usize]).collect());
    let mut used = vec![false; positions.len()];
    for f in &sub_faces {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let sub_pins: Vec<Pin> = pins.iter().copied().filter(|p| used.get(p.0 as usize) == Some(&true)).collect();
    let edges: HashSet<(u32, u32)> = sub_faces.iter().flat_map(|f| (0..3).map(move |c| edge_key(f[c], f[(c + 1) % 3]))).collect();
    let sub_seams: Vec<[u32; 2]> = seams.iter().copied().filter(|s| edges.contains(&edge_key(s[0], s[1]))).collect();
    let mut opts = options.clone();
    opts.auto_cut = true;
    if opts.solver().fixed_vertex.is_some_and(|v| !used.get(v as usize).copied().unwrap_or(false)) {
        opts.strategy.solver.fixed_vertex = None;
    }
    let result = unwrap_unmended(positions, &sub_faces, &sub_seams, &sub_pins, &opts, sub_groups.as_deref())?;
    let mut reports = result.islands;
    for report in &mut reports {
        for f in report.faces.iter_mut() {
            *f = active[*f as usize];
        }
    }
    for (k, &f) in active.iter().enumerate() {
        uv[f as usize] = result.corner_uv[k];
    }
    for group in result.duplicate_faces {
        let mut group: Vec<u32> = group.into_iter().map(|f| active[f as usize]).collect();
        group.sort_unstable();
        if !duplicates.contains(&group) {
            duplicates.push(group);
        }
    }
    Ok(reports)
}

/// Chart borders: the edges between faces of different charts, plus the
/// user's seams.
pub(super) fn border_seams(faces: &[[u32; 3]], label: &[u32], user: &[[u32; 2]]) -> Vec<[u32; 2]> {
    let mut first: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 2);
    let mut out: Vec<[u32; 2]> = user.to_vec();
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            let key = edge_key(face[c], face[(c + 1) % 3]);
            match first.get(&key) {
                Some(&g) if label[g as usize] != label[f] => out.push([key.0, key.1]),
                Some(_) => {}
                None => {
                    first.insert(key, f as u32);
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
