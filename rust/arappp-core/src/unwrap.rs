//! The unwrap of a mesh as Blender has it: seams, several islands, pins.
//! Per-corner UVs (#F×3×2, input face order), Blender's per-loop model.
//!
//! The pipeline: validate the global input, [`cut_along_seams`], split into
//! [`islands`], then per island (in parallel, each failure contained):
//! orientation check, [`Topology::new`], automatic cut of closed and
//! higher-genus islands ([`auto_cut`]) or a [`MeshError::ClosedIsland`]
//! naming it, pins, and ARAP++ ([`crate::solver::arappp`], which dispatches
//! genus-0 islands with several boundary loops to §4.5).
//!
//! Conventions:
//! * Every island stays in its own UV frame (where ARAP++ put it, or where
//!   its pins put it). Nothing is packed here: the Blender operator packs
//!   afterwards with `bpy.ops.uv.pack_islands`, which also respects pins.
//! * A pin names an input vertex. It pins EVERY copy of that vertex, in every
//!   island, to the same UV: a pin on a seam vertex holds both sides of the
//!   seam together at that point, which is what pinning one 3D point means.
//!   The same holds for copies made by the automatic cut.
//! * `options.fixed_vertex` (an input vertex id) is used by the island that
//!   holds it (its first copy there); other islands pick their own (§4.3).
//! * Orientation: an island whose faces can be oriented consistently but are
//!   not (flipped normals in Blender) is [`MeshError::InconsistentOrientation`]
//!   from [`Topology::new`], fixable by recalculating normals; an island no
//!   orientation fits (a Möbius strip) is [`MeshError::NonOrientable`]. The
//!   core never reorients silently: the UVs of a flipped face would come back
//!   mirrored against its normal.
//! * Errors of an island name INPUT vertex and face ids, not local ones.

use crate::cut::{cut_along_seams, CutMesh};
use crate::cutgraph::{auto_cut, CutGraph};
use crate::error::MeshError;
use crate::islands::{islands, orientation, Island};
use crate::metrics::{distortion, Metrics};
use crate::options::Options;
use crate::solver::{IterationRecord, Timings};

use crate::topology::{check_duplicate_faces, check_face_indices, check_positions, Topology};
use rayon::prelude::*;
use std::time::Instant;

/// A pinned vertex and its UV, a hard constraint of the global phase.
pub type Pin = (u32, [f64; 2]);

/// What happened to one island.
#[derive(Debug, Clone)]
pub struct IslandReport {
    /// Input face ids of the island, increasing.
    pub faces: Vec<u32>,
    /// Distortion of the island's final map; `None` if it failed.
    pub metrics: Option<Metrics>,
    /// Why the island could not be unwrapped; its corners are left at (0, 0).
    pub error: Option<MeshError>,
    pub history: Vec<IterationRecord>,
    pub timings: Timings,
    /// Genus and boundary loops of the island as cut by the seams (before
    /// any automatic cut); `None` if it failed validation before that.
    pub genus: Option<i64>,
    pub boundaries: Option<usize>,
    /// The automatic cut, as pairs of INPUT vertex ids, if one was made.
    pub auto_seams: Vec<[u32; 2]>,
    /// Total 3D length of the automatic cut (0 if none).
    pub auto_seam_length: f64,
    /// Pins applied to the island (one per pinned local vertex copy).
    pub pins: usize,
}

/// Result of [`unwrap`].
#[derive(Debug, Clone)]
pub struct Unwrap {
    /// UV of every face corner, `[face][corner] = [u, v]`, input face order.
    pub corner_uv: Vec<[[f64; 2]; 3]>,
    /// Distortion over all islands that worked (default if none did).
    pub metrics: Metrics,
    /// Per-iteration history of the largest island that worked.
    pub history: Vec<IterationRecord>,
    /// Islands ordered by their first input face.
    pub islands: Vec<IslandReport>,
    /// Per-phase times summed over islands; `total` is the wall time of the call.
    pub timings: Timings,
}

/// Unwraps `faces` (F×3 over `positions` V×3, cut along `seams` S×2 of
/// vertex ids) with ARAP++, holding `pins` exactly.
///
/// Returns `Err` only for input that no island could survive: invalid
/// options, an out-of-range face index, a non-finite coordinate, an empty
/// mesh, a seam that is not an edge, an invalid pin (out of range, on no
/// face, non-finite, or the same vertex pinned to two UVs). An island that
/// fails is reported in [`Unwrap::islands`] and never blocks the others.
pub fn unwrap(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
) -> Result<Unwrap, MeshError> {
    let start = Instant::now();
    options.validate()?;
    if positions.is_empty() || faces.is_empty() {
        return Err(MeshError::Empty { vertices: positions.len(), faces: faces.len() });
    }
    check_positions(positions)?;
    if let Some(v) = options.fixed_vertex.filter(|&v| v as usize >= positions.len()) {
        return Err(MeshError::InvalidFixedVertex { vertex: v });
    }
    // Checked before cutting: cutting would open a duplicate face's edges
    // like a seam and report a misleading boundary count instead.
    check_face_indices(positions.len(), faces)?;
    check_duplicate_faces(faces)?;
    let cut = cut_along_seams(positions.len(), faces, seams)?;
    let pin_uv = pin_table(positions.len(), faces, pins)?;

    let parts = islands(&cut);
    let outcomes: Vec<(IslandReport, Vec<[[f64; 2]; 3]>)> = parts
        .par_iter()
        .enumerate()
        .map(|(k, island)| island_unwrap(k, island, positions, &pin_uv, options))
        .collect();

    let mut corner_uv = vec![[[0.0; 2]; 3]; faces.len()];
    let mut ok_faces = Vec::new();
    let mut ok_uv = Vec::new();
    let mut timings = Timings::default();
    let mut largest: Option<&IslandReport> = None;
    for (report, uv) in &outcomes {
        // Every phase summed over islands; `total` stays the call's wall time.
        timings.add(&report.timings);
        if report.error.is_none() {
            for (i, &f) in report.faces.iter().enumerate() {
                corner_uv[f as usize] = uv[i];
                ok_faces.push(faces[f as usize]);
                ok_uv.push(uv[i]);
            }
            if largest.is_none_or(|l| l.faces.len() < report.faces.len()) {
                largest = Some(report);
            }
        }
    }
    let metrics = if ok_faces.is_empty() { Metrics::default() } else { distortion(positions, &ok_faces, &ok_uv)? };
    let history = largest.map(|r| r.history.clone()).unwrap_or_default();
    timings.total = start.elapsed().as_secs_f64();
    Ok(Unwrap { corner_uv, metrics, history, islands: outcomes.into_iter().map(|o| o.0).collect(), timings })
}

/// Pinned UV of every input vertex (length V), validated.
fn pin_table(vertex_count: usize, faces: &[[u32; 3]], pins: &[Pin]) -> Result<Vec<Option<[f64; 2]>>, MeshError> {
    let mut used = vec![false; vertex_count];
    for face in faces {
        for &v in face {
            used[v as usize] = true;
        }
    }
    let mut table: Vec<Option<[f64; 2]>> = vec![None; vertex_count];
    for (index, &(vertex, uv)) in pins.iter().enumerate() {
        let bad = |reason: &str| MeshError::InvalidPin { index, vertex, uv, reason: reason.into() };
        if vertex as usize >= vertex_count {
            return Err(bad(&format!("the mesh has only {vertex_count} vertices")));
        }
        if !used[vertex as usize] {
            return Err(bad("the vertex is on no face"));
        }
        if !uv.iter().all(|c| c.is_finite()) {
            return Err(bad("the UV is not finite"));
        }
        match table[vertex as usize] {
            Some(prev) if prev != uv => return Err(bad(&format!("the vertex is already pinned at {prev:?}"))),
            _ => table[vertex as usize] = Some(uv),
        }
    }
    // Two input vertices pinned to one point admit no valid map (the path
    // between them would have zero length). Copies of one vertex made by a
    // seam may share a pin: that holds the seam closed at that point.
    let mut by_uv: Vec<(u64, u64, u32)> = pins.iter().map(|&(v, uv)| (uv[0].to_bits(), uv[1].to_bits(), v)).collect();
    by_uv.sort_unstable();
    by_uv.dedup();
    if let Some(w) = by_uv.windows(2).find(|w| w[0].0 == w[1].0 && w[0].1 == w[1].1) {
        let index = pins.iter().position(|p| p.0 == w[1].2).unwrap_or(0);
        let (vertex, uv) = pins[index];
        return Err(MeshError::InvalidPin { index, vertex, uv, reason: format!("vertex {} is pinned to the same UV", w[0].2) });
    }
    Ok(table)
}

/// One island, start to finish: its report and per-corner UVs (local face order).
fn island_unwrap(
    index: usize,
    island: &Island,
    input_positions: &[[f64; 3]],
    pin_uv: &[Option<[f64; 2]>],
    options: &Options,
) -> (IslandReport, Vec<[[f64; 2]; 3]>) {
    let start = Instant::now();
    let mut report = IslandReport {
        faces: island.face_ids.clone(),
        metrics: None,
        error: None,
        history: Vec::new(),
        timings: Timings::default(),
        genus: None,
        boundaries: None,
        auto_seams: Vec::new(),
        auto_seam_length: 0.0,
        pins: 0,
    };
    let positions = island.positions(input_positions);
    let uv = match solve_island(index, island, &positions, pin_uv, options, &mut report) {
        Ok(uv) => uv,
        Err(e) => {
            report.error = Some(e);
            vec![[[0.0; 2]; 3]; island.faces.len()]
        }
    };
    report.timings.total = start.elapsed().as_secs_f64();
    (report, uv)
}

/// Validates, cuts if needed, pins and solves one island; per-corner UVs in local face order.
fn solve_island(
    index: usize,
    island: &Island,
    positions: &[[f64; 3]],
    pin_uv: &[Option<[f64; 2]>],
    options: &Options,
    report: &mut IslandReport,
) -> Result<Vec<[[f64; 2]; 3]>, MeshError> {
    // Errors leave this function in input ids.
    orientation(&island.faces).map_err(|e| to_input_ids(e, island, None))?;
    let topology = Topology::new(island.vertex_count(), &island.faces).map_err(|e| to_input_ids(e, island, None))?;
    let (genus, boundaries) = (topology.genus(), topology.boundary_loops.len());
    report.genus = Some(genus);
    report.boundaries = Some(boundaries);

    // A disk, or genus 0 with holes (§4.5), goes to the solver as it is.
    let needs_cut = boundaries == 0 || genus > 0;
    let recut: Option<CutMesh> = if needs_cut {
        if !options.auto_cut {
            return Err(MeshError::ClosedIsland { island: index, genus, boundaries });
        }
        let (cut, graph): (CutMesh, CutGraph) = auto_cut(positions, &island.faces, &topology)
            .map_err(|reason| MeshError::CutFailed { island: index, genus, boundaries, reason })?;
        report.auto_seams = graph.edges.iter().map(|e| e.map(|v| island.original_vertex[v as usize])).collect();
        report.auto_seam_length = graph.length;
        Some(cut)
    } else {
        None
    };

    // The mesh handed to the solver: the island, or the island cut to a disk.
    let to_island: Option<&[u32]> = recut.as_ref().map(|c| c.original_vertex.as_slice());
    let solve_faces: &[[u32; 3]] = recut.as_ref().map_or(&island.faces, |c| &c.faces);
    let solve_positions: Vec<[f64; 3]> = match to_island {
        Some(m) => m.iter().map(|&v| positions[v as usize]).collect(),
        None => positions.to_vec(),
    };
    let input_vertex = |v: usize| -> u32 {
        let in_island = to_island.map_or(v as u32, |m| m[v]);
        island.original_vertex[in_island as usize]
    };
    let pins: Vec<Pin> = (0..solve_positions.len())
        .filter_map(|v| pin_uv[input_vertex(v) as usize].map(|uv| (v as u32, uv)))
        .collect();
    report.pins = pins.len();

    let mut island_options = options.clone();
    island_options.fixed_vertex = options
        .fixed_vertex
        .and_then(|fixed| (0..solve_positions.len()).find(|&v| input_vertex(v) == fixed).map(|v| v as u32));

    // An island solved as it is reuses its topology; a cut one has new faces.
    let result = match recut {
        None => crate::solver::arappp_with_topology(&solve_positions, solve_faces, topology, &pins, &island_options),
        Some(_) => crate::solver::arappp_with_pins(&solve_positions, solve_faces, &pins, &island_options),
    }
    .map_err(|e| to_input_ids(e, island, to_island))?;
    report.history = result.history.clone();
    report.timings = result.timings;

    let corner_uv: Vec<[[f64; 2]; 3]> = solve_faces.iter().map(|f| f.map(|v| result.uv[v as usize])).collect();
    report.metrics = Some(distortion(&solve_positions, solve_faces, &corner_uv)?);
    Ok(corner_uv)
}

/// Rewrites the vertex and face ids of an island's error into input ids.
/// `to_island` maps the vertices of an automatically cut island back to the island's.
fn to_input_ids(e: MeshError, island: &Island, to_island: Option<&[u32]>) -> MeshError {
    let v = |x: u32| -> u32 {
        let in_island = to_island.map_or(Some(x), |m| m.get(x as usize).copied());
        in_island.and_then(|i| island.original_vertex.get(i as usize).copied()).unwrap_or(x)
    };
    let f = |x: usize| -> usize { island.face_ids.get(x).map_or(x, |&g| g as usize) };
    use MeshError::*;
    match e {
        RepeatedVertexInFace { face, vertex, corners } => RepeatedVertexInFace { face: f(face), vertex: v(vertex), corners: corners.map(v) },
        DuplicateFace { first, second, vertices } => DuplicateFace { first: f(first), second: f(second), vertices: vertices.map(v) },
        NonManifoldEdge { a, b, face_count, faces } => {
            NonManifoldEdge { a: v(a), b: v(b), face_count, faces: faces.into_iter().map(f).collect() }
        }
        InconsistentOrientation { a, b, first, second } => InconsistentOrientation { a: v(a), b: v(b), first: f(first), second: f(second) },
        NonManifoldVertex { vertex, fans } => NonManifoldVertex { vertex: v(vertex), fans },
        UnreferencedVertex { vertex } => UnreferencedVertex { vertex: v(vertex) },
        NonOrientable { face } => NonOrientable { face: f(face) },
        InvalidFixedVertex { vertex } => InvalidFixedVertex { vertex: v(vertex) },
        NonFiniteResult { vertex } => NonFiniteResult { vertex: v(vertex) },
        other => other,
    }
}
