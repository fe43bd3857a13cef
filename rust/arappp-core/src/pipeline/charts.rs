//! Auto Seams: a mesh cut into charts whose ARAP++ maps each meet a
//! distortion bound, are flip-free, do not overlap themselves and are not
//! mirrored, without an artist placing seams.
//!
//! The strategy is top-down, with the solver as the judge:
//! 1. every island of the mesh (as the user's seams cut it) is unwrapped as
//!    it is (closed or higher-genus charts through the automatic cut);
//! 2. a chart that misses the bound ([`ChartBound`]) is split in two along
//!    its normals ([`split_by_normals`], two proxies of Variational Shape
//!    Approximation, Cohen-Steiner et al. 2004), so the new seam runs where
//!    the surface turns most — along creases and round the far side of a
//!    limb — and both halves are unwrapped again, until every chart passes;
//! 3. neighbouring charts are merged back while the merged chart still passes
//!    ([`merge_round`]), because binary splits overshoot, and then each chart
//!    is dissolved into its neighbours where they all still pass
//!    ([`absorb_round`]).
//!
//! Every chart that comes back was checked on its final map, so the
//! guarantees hold by construction; a chart of one (non-degenerate) polygon
//! always passes, so the splitting ends.
//! See docs/DESIGN.md ("Auto Seams") for the measurements behind the choices.

use crate::analysis::overlap::overlaps;
use crate::error::MeshError;
use crate::global::system::Pin;
use crate::methods::run::Timings;
use crate::pipeline::options::Options;
use crate::pipeline::unwrap::{unwrap_unmended, IslandReport, Unwrap};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap, HashSet};
use std::time::Instant;

/// What every chart's map must satisfy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChartBound {
    /// Largest L²(S) stretch (Sander et al. 2001, normalised so 1 is ideal).
    pub l2_stretch: f64,
    /// Largest §3.2 area distortion of a chart on its own; `None` for no bound.
    pub area: Option<f64>,
    /// Rounds of pairwise merging after the splits (0: none).
    pub merge_rounds: usize,
}

/// The L² bound artists get by default: 10 % RMS stretch.
pub const DEFAULT_L2_BOUND: f64 = 1.1;

/// The per-chart §3.2 area distortion bound by default. L² alone lets a
/// chart keep limbs whose area shrinks where another grows, since it is an
/// average. 0.05 is where fandisk, a CAD part, is cut along its creases into
/// three near-developable charts (area 0.013; at 0.055 to 0.07 it stays at
/// four charts and 0.046), while the organic models keep 11–19 charts
/// (docs/DESIGN.md, "Auto Seams").
pub const DEFAULT_AREA_BOUND: f64 = 0.05;

impl Default for ChartBound {
    fn default() -> Self {
        ChartBound { l2_stretch: DEFAULT_L2_BOUND, area: Some(DEFAULT_AREA_BOUND), merge_rounds: 16 }
    }
}

impl ChartBound {
    pub fn with_l2_stretch(mut self, bound: f64) -> Self {
        self.l2_stretch = bound;
        self
    }
    pub fn with_area(mut self, bound: Option<f64>) -> Self {
        self.area = bound;
        self
    }
    pub fn with_merge_rounds(mut self, rounds: usize) -> Self {
        self.merge_rounds = rounds;
        self
    }
    fn validate(&self) -> Result<(), MeshError> {
        if !(self.l2_stretch >= 1.0 && self.l2_stretch.is_finite()) {
            return Err(MeshError::InvalidOption(format!(
                "the L2 stretch bound must be a finite number >= 1 (1 is an isometry), got {}",
                self.l2_stretch
            )));
        }
        if let Some(a) = self.area.filter(|a| !(*a >= 0.0 && a.is_finite())) {
            return Err(MeshError::InvalidOption(format!("the area distortion bound must be a finite number >= 0, got {a}")));
        }
        Ok(())
    }
}

/// Result of [`unwrap_charts`]: the unwrap, one island per chart, and the cut.
#[derive(Debug, Clone)]
pub struct Charts {
    /// UVs, metrics and one [`IslandReport`] per chart (faces in input ids).
    pub unwrap: Unwrap,
    /// (F,) chart of every face: its index in `unwrap.islands`.
    pub face_chart: Vec<u32>,
    /// The seams the charts add (chart borders and each chart's own automatic
    /// cut), as pairs of input vertex ids; the user's seams are not repeated.
    pub seams: Vec<[u32; 2]>,
    /// Total 3D length of `seams`.
    pub seam_length: f64,
    /// Charts that miss the bound (only charts that failed for another reason,
    /// such as a non-manifold edge, which no seam can mend).
    pub failed: usize,
}

#[inline]
fn edge_key(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn length(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn normalized(a: [f64; 3]) -> [f64; 3] {
    let l = length(a);
    if l > 0.0 {
        [a[0] / l, a[1] / l, a[2] / l]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Unit normal and area of every face.
fn face_frames(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<f64>) {
    faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| positions[v as usize]);
            let n = cross(sub(b, a), sub(c, a));
            (normalized(n), 0.5 * length(n))
        })
        .unzip()
}

/// Faces across each edge shared by exactly two faces that no seam cuts:
/// `neighbours[f][c]` is the face across f's edge from corner c to c+1.
fn face_neighbours(faces: &[[u32; 3]], seams: &HashSet<(u32, u32)>) -> Vec<[Option<u32>; 3]> {
    let mut by_edge: HashMap<(u32, u32), Vec<(u32, usize)>> = HashMap::with_capacity(faces.len() * 2);
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            by_edge.entry(edge_key(face[c], face[(c + 1) % 3])).or_default().push((f as u32, c));
        }
    }
    let mut neighbours = vec![[None; 3]; faces.len()];
    for (key, uses) in by_edge {
        if uses.len() == 2 && uses[0].0 != uses[1].0 && !seams.contains(&key) {
            let ((f, c), (g, d)) = (uses[0], uses[1]);
            neighbours[f as usize][c] = Some(g);
            neighbours[g as usize][d] = Some(f);
        }
    }
    neighbours
}

/// The principal direction of a set of unit normals (area-weighted), by
/// power iteration on their covariance about the mean: the direction along
/// which the chart's normals spread most.
fn principal_spread(chart: &[u32], normals: &[[f64; 3]], areas: &[f64]) -> [f64; 3] {
    let total: f64 = chart.iter().map(|&f| areas[f as usize]).sum::<f64>().max(f64::MIN_POSITIVE);
    let mut mean = [0.0; 3];
    for &f in chart {
        for k in 0..3 {
            mean[k] += areas[f as usize] * normals[f as usize][k] / total;
        }
    }
    let mut cov = [[0.0; 3]; 3];
    for &f in chart {
        let d = sub(normals[f as usize], mean);
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += areas[f as usize] * d[i] * d[j];
            }
        }
    }
    // Start off every axis so no symmetric spread hides behind a zero start.
    let mut x = normalized([0.57, 0.61, 0.55]);
    for _ in 0..64 {
        let y = [dot(cov[0], x), dot(cov[1], x), dot(cov[2], x)];
        if length(y) == 0.0 {
            break;
        }
        x = normalized(y);
    }
    x
}

/// Faces that must stay in one chart: the triangles of one polygon, whose
/// corners would otherwise take UVs from two charts.
struct Groups {
    /// (F,) group id of every face.
    group: Vec<u32>,
    /// Faces of every group, by group id.
    faces: Vec<Vec<u32>>,
}

impl Groups {
    fn new(face_group: Option<&[u32]>, face_count: usize) -> Result<Groups, MeshError> {
        let group: Vec<u32> = match face_group {
            None => (0..face_count as u32).collect(),
            Some(g) if g.len() == face_count => g.to_vec(),
            Some(g) => {
                return Err(MeshError::ShapeMismatch(format!("{face_count} faces but {} face groups", g.len())));
            }
        };
        let mut ids: HashMap<u32, u32> = HashMap::new();
        let mut faces: Vec<Vec<u32>> = Vec::new();
        let dense: Vec<u32> = group
            .iter()
            .enumerate()
            .map(|(f, g)| {
                let next = ids.len() as u32;
                let id = *ids.entry(*g).or_insert(next);
                if id as usize == faces.len() {
                    faces.push(Vec::new());
                }
                faces[id as usize].push(f as u32);
                id
            })
            .collect();
        Ok(Groups { group: dense, faces })
    }

    fn members(&self, f: u32) -> &[u32] {
        &self.faces[self.group[f as usize] as usize]
    }

    /// Whether a chart holds faces of more than one group (can be split).
    fn several(&self, chart: &[u32]) -> bool {
        chart.iter().any(|&f| self.group[f as usize] != self.group[chart[0] as usize])
    }
}

/// Splits a connected chart in two by its normals: two proxies (unit normals)
/// start at the extremes of the normals' principal spread, and Lloyd
/// iterations alternate region growing from one seed face per proxy (a face
/// joins the region whose proxy it deviates least from, cost a_f·|n_f − p|²,
/// the L^{2,1} metric of Variational Shape Approximation) with refitting each
/// proxy to its region's mean normal. Regions grow over `neighbours`, so both
/// halves are connected. Returns the faces of the second half; empty when the
/// chart cannot be split (a single face).
fn split_by_normals(
    chart: &[u32],
    normals: &[[f64; 3]],
    areas: &[f64],
    neighbours: &[[Option<u32>; 3]],
    label: &[u32],
    groups: &Groups,
) -> Vec<u32> {
    if chart.len() < 2 {
        return Vec::new();
    }
    let own = label[chart[0] as usize];
    let e = principal_spread(chart, normals, areas);
    let by = |f: &u32| (dot(normals[*f as usize], e), Reverse(*f));
    let s0 = *chart.iter().max_by(|a, b| by(a).partial_cmp(&by(b)).unwrap()).unwrap();
    let s1 = *chart.iter().min_by(|a, b| by(a).partial_cmp(&by(b)).unwrap()).unwrap();
    let (mut seeds, mut proxies) = ([s0, s1], [normals[s0 as usize], normals[s1 as usize]]);
    if s0 == s1 {
        // All normals equal (a flat chart): split by distance instead.
        seeds[1] = *chart.iter().find(|&&f| f != s0).unwrap();
    }
    let cost = |f: u32, p: [f64; 3]| areas[f as usize] * dot(sub(normals[f as usize], p), sub(normals[f as usize], p));
    let mut region: HashMap<u32, u8> = HashMap::with_capacity(chart.len());
    for _ in 0..8 {
        region.clear();
        // Costs are compared as integers (bits of a non-negative f64) so ties
        // break by face id and the result does not depend on hashing.
        let mut heap: BinaryHeap<Reverse<(u64, u32, u8, u32)>> = BinaryHeap::new();
        let mut order = 0u32;
        for (r, &s) in seeds.iter().enumerate() {
            heap.push(Reverse((0, order, r as u8, s)));
            order += 1;
        }
        while let Some(Reverse((_, _, r, f))) = heap.pop() {
            if region.contains_key(&f) {
                continue;
            }
            // A face takes its whole group (the polygon it was cut from) along.
            for &m in groups.members(f) {
                region.insert(m, r);
            }
            for &m in groups.members(f) {
                for g in neighbours[m as usize].iter().flatten() {
                    if label[*g as usize] == own && !region.contains_key(g) {
                        heap.push(Reverse((cost(*g, proxies[r as usize]).to_bits(), order, r, *g)));
                        order += 1;
                    }
                }
            }
        }
        let mut changed = false;
        for r in 0..2u8 {
            let members = chart.iter().filter(|f| region.get(f) == Some(&r));
            let mut sum = [0.0; 3];
            for &f in members.clone() {
                for k in 0..3 {
                    sum[k] += areas[f as usize] * normals[f as usize][k];
                }
            }
            let p = normalized(sum);
            proxies[r as usize] = p;
            let best = members.min_by(|a, b| (cost(**a, p), **a).partial_cmp(&(cost(**b, p), **b)).unwrap()).copied();
            if let Some(best) = best {
                if best != seeds[r as usize] {
                    seeds[r as usize] = best;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let second: Vec<u32> = chart.iter().copied().filter(|f| region.get(f) == Some(&1)).collect();
    if second.is_empty() || second.len() == chart.len() {
        // Proxies collapsed onto one region: halve by face order instead,
        // whole groups at a time.
        let mut ids: Vec<u32> = chart.iter().map(|&f| groups.group[f as usize]).collect();
        ids.sort_unstable();
        ids.dedup();
        let upper: HashSet<u32> = ids[ids.len() / 2..].iter().copied().collect();
        return chart.iter().copied().filter(|&f| upper.contains(&groups.group[f as usize])).collect();
    }
    second
}

/// Angle defect of every vertex of the mesh, 0 on its boundary (edges of
/// one face or of more than two).
fn vertex_defects(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<f64> {
    let angles = crate::mesh::geometry::corner_angles(&crate::mesh::geometry::corner_lengths(positions, faces));
    let mut uses: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 2);
    for face in faces {
        for c in 0..3 {
            *uses.entry(edge_key(face[c], face[(c + 1) % 3])).or_default() += 1;
        }
    }
    let mut is_boundary = vec![false; positions.len()];
    for (&(a, b), &n) in &uses {
        if n != 2 {
            is_boundary[a as usize] = true;
            is_boundary[b as usize] = true;
        }
    }
    crate::mesh::geometry::angle_defects(positions.len(), faces, &angles, &is_boundary)
}

/// Whether one chart's map meets the bound: solved, L² within it, nothing
/// flipped, positive total area (not mirrored), and a UV
/// boundary that does not cross itself.
fn chart_passes(report: &IslandReport, uv: &[[[f64; 2]; 3]], faces: &[[u32; 3]], bound: &ChartBound) -> bool {
    let Some(m) = report.metrics else { return false };
    // Degenerate UV faces are not asked about: a sliver of the surface maps to
    // a sliver, and no seam changes that.
    if !(m.l2_stretch <= bound.l2_stretch) || m.flipped > 0 || bound.area.is_some_and(|a| !(m.area <= a)) {
        return false;
    }
    let chart_faces: Vec<[u32; 3]> = report.faces.iter().map(|&f| faces[f as usize]).collect();
    let chart_uv: Vec<[[f64; 2]; 3]> = report.faces.iter().map(|&f| uv[f as usize]).collect();
    let area: f64 = chart_uv.iter().map(|t| crate::mesh::geometry::signed_area_2d(t[0], t[1], t[2])).sum();
    if !(area > 0.0) {
        return false;
    }
    overlaps(&chart_faces, &chart_uv).map(|o| o.overlapping.is_empty()).unwrap_or(false)
}

/// Whether a chart's plain map folds some faces but meets the bound in
/// every other respect, so that the flip-free strategy may make it pass.
fn folds_but_meets_bound(report: &IslandReport, bound: &ChartBound) -> bool {
    report.metrics.is_some_and(|m| m.flipped > 0 && m.l2_stretch <= bound.l2_stretch && bound.area.is_none_or(|a| m.area <= a))
}

/// Unwraps the faces `active` (input ids) as charts: one core [`unwrap`] of
/// that sub-mesh with every chart border as a seam. Returns, per chart, its
/// report (faces in input ids) and its UVs in input face order (`uv[f]` set
/// for its faces). `face_group` (input ids) keeps automatic cuts out of polygons.
#[allow(clippy::too_many_arguments)] // private, called from three places; a struct would only rename them
fn solve_charts(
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
fn border_seams(faces: &[[u32; 3]], label: &[u32], user: &[[u32; 2]]) -> Vec<[u32; 2]> {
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

/// Which neighbour a face of a dissolved chart joins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Share {
    /// The nearest over the chart's faces from the shared border.
    Nearest,
    /// The one whose mean normal the face deviates least from.
    Normals,
}

impl Share {
    /// Tries of one way of sharing, each without the neighbours that missed
    /// the bound in the one before. Normals get two: with one, spot keeps
    /// 14 charts; a third took homer's whole-map area distortion from
    /// 0.0377 to 0.0406 for one chart (docs/DESIGN.md, "Auto Seams").
    fn tries(self) -> usize {
        match self {
            Share::Nearest => 3,
            Share::Normals => 2,
        }
    }
}

/// State of the search: a label per face and, per chart label, whether the
/// chart passed and its report.
struct Search<'a> {
    positions: &'a [[f64; 3]],
    faces: &'a [[u32; 3]],
    user_seams: &'a [[u32; 2]],
    pins: &'a [Pin],
    options: &'a Options,
    bound: ChartBound,
    normals: Vec<[f64; 3]>,
    areas: Vec<f64>,
    neighbours: Vec<[Option<u32>; 3]>,
    groups: Groups,
    /// The caller's polygon of every face, if given (automatic cuts of
    /// closed charts keep out of polygons).
    face_group: Option<&'a [u32]>,
    label: Vec<u32>,
    uv: Vec<[[f64; 2]; 3]>,
    /// Final report per label, for charts that passed or can never pass.
    done: HashMap<u32, (IslandReport, bool)>,
    /// Groups of input faces on the same three vertices, as the core's
    /// unwrap set them apart (each face a chart of its own).
    duplicates: Vec<Vec<u32>>,
    /// Pairs of charts (labels) whose merge was tried and missed the bound:
    /// the next round pairs each chart with its next-best neighbour instead.
    refused: HashSet<(u32, u32)>,
    next_label: u32,
    timings: Timings,
    /// Angle defect of every vertex (0 on the mesh boundary).
    defect: Vec<f64>,
    /// Faces around every vertex.
    valence: Vec<u32>,
}

/// A chart whose inside holds more net Gaussian curvature than this (in
/// radians; a hemisphere holds 2π) is split without being solved: no chart
/// above 4.1 met the default bound on the six real models, and a closed
/// model's first solves (the whole model, its halves) are the costliest
/// (docs/DESIGN.md, "Auto Seams").
const UNSOLVED_SPLIT_CURVATURE: f64 = 2.0 * std::f64::consts::PI;

impl Search<'_> {
    /// Net Gaussian curvature (the sum of angle defects) of the vertices
    /// inside a chart (all of whose faces are in it), in absolute value.
    fn curvature(&self, chart: &[u32]) -> f64 {
        let mut count: HashMap<u32, u32> = HashMap::with_capacity(chart.len());
        for &f in chart {
            for v in self.faces[f as usize] {
                *count.entry(v).or_default() += 1;
            }
        }
        let mut inside: Vec<u32> = count.into_iter().filter(|&(v, c)| c == self.valence[v as usize]).map(|(v, _)| v).collect();
        // Summed in vertex order, so the figure does not depend on hashing.
        inside.sort_unstable();
        inside.iter().map(|&v| self.defect[v as usize]).sum::<f64>().abs()
    }

    /// Splits the charts of `active` whose curvature rules out a map within
    /// the bound ([`UNSOLVED_SPLIT_CURVATURE`]), and their halves, without
    /// solving them.
    fn split_unsolvable(&mut self, active: &[u32]) {
        let mut by_label: HashMap<u32, Vec<u32>> = HashMap::new();
        for &f in active {
            by_label.entry(self.label[f as usize]).or_default().push(f);
        }
        let mut queue: Vec<Vec<u32>> = by_label.into_values().collect();
        queue.sort_unstable_by_key(|c| Reverse(c[0]));
        while let Some(chart) = queue.pop() {
            if !(self.groups.several(&chart) && self.curvature(&chart) > UNSOLVED_SPLIT_CURVATURE) {
                continue;
            }
            let second = split_by_normals(&chart, &self.normals, &self.areas, &self.neighbours, &self.label, &self.groups);
            if second.is_empty() {
                continue;
            }
            self.relabel(&chart);
            self.relabel(&second);
            let in_second: HashSet<u32> = second.iter().copied().collect();
            queue.push(chart.into_iter().filter(|f| !in_second.contains(f)).collect());
            queue.push(second);
        }
    }
    /// Adds the per-phase times of one solve's charts (every trial counts:
    /// that is where Auto Seams spends its time); `total` stays the wall time.
    fn add_timings(&mut self, reports: &[IslandReport]) {
        for r in reports {
            let total = self.timings.total;
            self.timings.add(&r.timings);
            self.timings.total = total;
        }
    }

    /// Splits until every chart passes or cannot be split.
    ///
    /// Each round solves the active charts with plain ARAP++ first: a plain
    /// map that meets the bound is flip-free and is kept as it is, and one
    /// that misses it on stretch, area or overlap is split without paying for
    /// the flip-free strategy. Only a chart whose plain map folds but
    /// otherwise meets the bound is solved again with the flip-free strategy
    /// (when the options ask for it), and judged on that map.
    fn split_until_bounded(&mut self) -> Result<(), MeshError> {
        let plain = self.options.clone().with_no_flip(false);
        let mut active: Vec<u32> = (0..self.faces.len() as u32).collect();
        while !active.is_empty() {
            self.split_unsolvable(&active);
            let seams = border_seams(self.faces, &self.label, self.user_seams);
            let reports = solve_charts(
                self.positions,
                self.faces,
                &active,
                &seams,
                self.pins,
                &plain,
                &mut self.uv,
                &mut self.duplicates,
                self.face_group,
            )?;
            self.add_timings(&reports);
            let mut next_active = Vec::new();
            let mut refold = Vec::new();
            for report in reports {
                if self.options.no_flip() && folds_but_meets_bound(&report, &self.bound) {
                    self.relabel(&report.faces);
                    refold.extend_from_slice(&report.faces);
                } else {
                    self.judge(report, &mut next_active);
                }
            }
            if !refold.is_empty() {
                refold.sort_unstable();
                let seams = border_seams(self.faces, &self.label, self.user_seams);
                let reports = solve_charts(
                    self.positions,
                    self.faces,
                    &refold,
                    &seams,
                    self.pins,
                    self.options,
                    &mut self.uv,
                    &mut self.duplicates,
                    self.face_group,
                )?;
                self.add_timings(&reports);
                for report in reports {
                    self.judge(report, &mut next_active);
                }
            }
            next_active.sort_unstable();
            active = next_active;
        }
        Ok(())
    }

    /// Gives the faces of one chart a fresh label of their own.
    fn relabel(&mut self, faces: &[u32]) -> u32 {
        let chart = self.next_label;
        self.next_label += 1;
        for &f in faces {
            self.label[f as usize] = chart;
        }
        chart
    }

    /// Keeps a chart that passes (or that no cut can mend), or splits it and
    /// queues its faces for the next round.
    fn judge(&mut self, report: IslandReport, next_active: &mut Vec<u32>) {
        // One label per chart: a chart found by the unwrap (the user's
        // islands, in the first round) gets a fresh label.
        let chart = self.relabel(&report.faces);
        let passes = chart_passes(&report, &self.uv, self.faces, &self.bound);
        // Only distortion, flips and overlap are mended by cutting; an island
        // the core refused for its topology keeps its error.
        let splittable = self.groups.several(&report.faces)
            && matches!(report.error, None | Some(MeshError::NoFlipFreeMap { .. }) | Some(MeshError::CutFailed { .. }));
        if passes || !splittable {
            self.done.insert(chart, (report, passes));
            return;
        }
        let second = split_by_normals(&report.faces, &self.normals, &self.areas, &self.neighbours, &self.label, &self.groups);
        self.relabel(&second);
        next_active.extend_from_slice(&report.faces);
    }

    /// Neighbouring passing charts whose merge has not been tried.
    fn untried_pairs(&self) -> usize {
        let mut pairs = HashSet::new();
        for (f, n) in self.neighbours.iter().enumerate() {
            for g in n.iter().flatten() {
                let (a, b) = (self.label[f], self.label[*g as usize]);
                let passing = |l: u32| self.done.get(&l).is_some_and(|d| d.1);
                if a < b && passing(a) && passing(b) && !self.refused.contains(&(a, b)) {
                    pairs.insert((a, b));
                }
            }
        }
        pairs.len()
    }

    /// One round of merging: each passing chart proposes the neighbour it
    /// shares the longest border with (among pairs not yet refused);
    /// proposals that pair two charts not already paired are solved together
    /// (one core call, islands in parallel), and a merged chart that passes
    /// replaces its two halves.
    fn merge_round(&mut self) -> Result<usize, MeshError> {
        let mut shared: HashMap<(u32, u32), f64> = HashMap::new();
        for (f, face) in self.faces.iter().enumerate() {
            let a = self.label[f];
            for c in 0..3 {
                if let Some(g) = self.neighbours[f][c] {
                    let b = self.label[g as usize];
                    if a < b {
                        let len = length(sub(self.positions[face[c] as usize], self.positions[face[(c + 1) % 3] as usize]));
                        *shared.entry((a, b)).or_default() += len;
                    }
                }
            }
        }
        let passing = |l: &u32| self.done.get(l).is_some_and(|d| d.1);
        let mut candidates: Vec<((u32, u32), f64)> =
            shared.into_iter().filter(|(pair, _)| passing(&pair.0) && passing(&pair.1) && !self.refused.contains(pair)).collect();
        // Longest border first; ties by label, so the pairing is reproducible.
        candidates.sort_by(|x, y| y.1.partial_cmp(&x.1).unwrap().then(x.0.cmp(&y.0)));
        let mut taken = HashSet::new();
        let mut pairs = Vec::new();
        for ((a, b), _) in candidates {
            if !taken.contains(&a) && !taken.contains(&b) {
                taken.insert(a);
                taken.insert(b);
                pairs.push((a, b));
            }
        }
        if pairs.is_empty() {
            return Ok(0);
        }
        // Trial labels: each pair shares its first chart's label.
        let mut trial = self.label.clone();
        let pair_of: HashMap<u32, u32> = pairs.iter().flat_map(|&(a, b)| [(a, a), (b, a)]).collect();
        let mut active = Vec::new();
        for (f, l) in trial.iter_mut().enumerate() {
            if let Some(&to) = pair_of.get(l) {
                *l = to;
                active.push(f as u32);
            }
        }
        let seams = border_seams(self.faces, &trial, self.user_seams);
        let mut trial_uv = self.uv.clone();
        // Merges are tried with plain ARAP++ only: a merged chart that folds
        // is refused rather than paid for with the flip-free strategy.
        let plain = self.options.clone().with_no_flip(false);
        let reports =
            solve_charts(self.positions, self.faces, &active, &seams, self.pins, &plain, &mut trial_uv, &mut Vec::new(), self.face_group)?;
        self.add_timings(&reports);
        let mut merged = 0;
        for report in reports {
            let first = report.faces[0] as usize;
            let (a, b) = match pairs.iter().find(|&&(a, _)| a == trial[first]) {
                Some(&p) => p,
                None => continue,
            };
            // Two charts that touch only through a non-manifold edge come back
            // as two islands: that is no merge.
            let size = |l: u32| self.done.get(&l).map_or(0, |d| d.0.faces.len());
            if report.faces.len() != size(a) + size(b) {
                continue;
            }
            if chart_passes(&report, &trial_uv, self.faces, &self.bound) {
                for &f in &report.faces {
                    self.label[f as usize] = a;
                    self.uv[f as usize] = trial_uv[f as usize];
                }
                self.done.remove(&b);
                self.done.insert(a, (report, true));
                merged += 1;
            } else {
                self.refused.insert((a, b));
            }
        }
        Ok(merged)
    }

    /// Tries to dissolve every passing chart, smallest first, into the
    /// passing charts around it: each of its polygons joins the neighbour it
    /// is nearest to (over the chart's faces, from the shared border), and
    /// the grown neighbours are solved together (plain ARAP++, as merges
    /// are). The chart is gone when every grown neighbour still passes; a
    /// neighbour that misses the bound is left out and the others take its
    /// share (at most three tries); if none passes, each polygon joins the
    /// neighbour whose mean normal it is closest to instead (two more tries,
    /// [`Share`]); else nothing changes. Where no neighbour
    /// can take a whole chart (a refused merge), several can each take a
    /// part. Returns how many charts were dissolved.
    ///
    /// The next few charts in that order are tried in parallel on the same
    /// state and accepted in order. A trial reads only its chart's
    /// neighbourhood (the chart and the charts beside it) and accepting one
    /// changes only its own, so a trial stays valid unless an accepted
    /// chart before it in the batch has a neighbourhood that meets its own;
    /// the first one that does is tried again in the next batch. Most trials
    /// are refused and change nothing, so the charts are the same as trying
    /// them one by one.
    fn absorb_round(&mut self) -> Result<usize, MeshError> {
        use rayon::prelude::*;
        let passing = |done: &HashMap<u32, (IslandReport, bool)>, l: u32| done.get(&l).is_some_and(|d| d.1);
        let mut order: Vec<(usize, u32, u32)> =
            self.done.iter().filter(|(_, d)| d.1).map(|(&l, d)| (d.0.faces.len(), d.0.faces[0], l)).collect();
        order.sort_unstable();
        let plain = self.options.clone().with_no_flip(false);
        let width = rayon::current_num_threads().max(1);
        let mut absorbed = 0;
        let mut next = 0;
        while next < order.len() {
            // (index in `order`, chart, its neighbourhood now).
            let mut batch: Vec<(usize, u32, HashSet<u32>)> = Vec::new();
            let mut k = next;
            while k < order.len() && batch.len() < width {
                let chart = order[k].2;
                if passing(&self.done, chart) {
                    batch.push((k, chart, self.neighbourhood(chart)));
                }
                k += 1;
            }
            next = k;
            let this = &*self;
            let outcomes: Vec<_> = batch.par_iter().map(|(_, chart, _)| this.absorb_chart(*chart, &plain)).collect();
            let mut changed: HashSet<u32> = HashSet::new();
            for ((at, chart, around), outcome) in batch.into_iter().zip(outcomes) {
                if !around.is_disjoint(&changed) {
                    next = at;
                    break;
                }
                let (accepted, timings) = outcome?;
                for t in &timings {
                    let total = self.timings.total;
                    self.timings.add(t);
                    self.timings.total = total;
                }
                let Some((trial, reports, trial_uv)) = accepted else { continue };
                for r in &reports {
                    for &f in &r.faces {
                        self.uv[f as usize] = trial_uv[f as usize];
                    }
                }
                // Only the chart's own faces change label: the trial's other
                // labels are the batch's state, which an earlier accepted
                // chart may have changed outside this neighbourhood.
                for &f in &self.done[&chart].0.faces {
                    self.label[f as usize] = trial[f as usize];
                }
                self.done.remove(&chart);
                for r in reports {
                    let l = self.label[r.faces[0] as usize];
                    self.done.insert(l, (r, true));
                }
                changed.extend(around);
                absorbed += 1;
            }
        }
        Ok(absorbed)
    }

    /// A chart's label and the labels of the charts beside it: all that an
    /// absorb trial of it reads and all that accepting it changes.
    fn neighbourhood(&self, chart: u32) -> HashSet<u32> {
        let mut around: HashSet<u32> = HashSet::from([chart]);
        for &f in &self.done[&chart].0.faces {
            for g in self.neighbours[f as usize].iter().flatten() {
                around.insert(self.label[*g as usize]);
            }
        }
        around
    }

    /// The tries of [`Search::absorb_round`] for one chart, on the state as
    /// it is: the accepted trial's labels, reports and UVs, if one passed,
    /// and the timings of every chart every try solved.
    #[allow(clippy::type_complexity)] // private, one caller
    fn absorb_chart(
        &self,
        chart: u32,
        plain: &Options,
    ) -> Result<(Option<(Vec<u32>, Vec<IslandReport>, Vec<[[f64; 2]; 3]>)>, Vec<Timings>), MeshError> {
        let faces_of_chart = &self.done[&chart].0.faces;
        let mut trials = Vec::new();
        // Grown charts that passed in an earlier try, by their sorted faces:
        // a neighbour whose share is the same in the next try is not solved
        // again (a chart's solve depends on its faces alone).
        let mut solved: HashMap<Vec<u32>, (IslandReport, Vec<[[f64; 2]; 3]>)> = HashMap::new();
        // Faces go to the nearest neighbour first; where no try of that
        // passes, to the neighbour whose normals they are closest to, so the
        // new borders run where the surface turns, as the split's do. Not
        // where every neighbour missed the bound with its nearest faces, the
        // most compact share it can get: on the six real models no such chart
        // was dissolved by normals, and they were 6–62 % of the normals' work.
        let mut every_neighbour_missed = false;
        for share in [Share::Nearest, Share::Normals] {
            if share == Share::Normals && every_neighbour_missed {
                break;
            }
            // Neighbours allowed to take faces; one whose grown map misses
            // the bound is left out of the next try.
            let mut allowed: Option<HashSet<u32>> = None;
            for _ in 0..share.tries() {
                let Some(trial_result) = self.absorb_trial(chart, faces_of_chart, allowed.as_ref(), plain, &solved, share)? else { break };
                let (trial, reports, trial_uv, failing, timings) = trial_result;
                trials.extend(timings);
                if failing.is_empty() {
                    return Ok((Some((trial, reports, trial_uv)), trials));
                }
                let keep: HashSet<u32> = reports.iter().map(|r| trial[r.faces[0] as usize]).filter(|l| !failing.contains(l)).collect();
                if keep.is_empty() {
                    every_neighbour_missed = allowed.is_none();
                    break;
                }
                for r in reports.iter().filter(|r| keep.contains(&trial[r.faces[0] as usize])) {
                    let mut key = r.faces.clone();
                    key.sort_unstable();
                    let uv = r.faces.iter().map(|&f| trial_uv[f as usize]).collect();
                    solved.insert(key, (r.clone(), uv));
                }
                allowed = Some(keep);
            }
        }
        Ok((None, trials))
    }

    /// One try of [`Search::absorb_round`]: grows the passing neighbours of
    /// `chart` (those in `allowed`, if given) over its faces and solves them.
    /// Returns the trial labels, the grown charts' reports and UVs and the
    /// labels of those that miss the bound, and the timings of the charts it
    /// solved; `None` if the allowed neighbours cannot reach every face of
    /// the chart. A grown chart found in `solved` is taken from there.
    /// `share` says which neighbour each face joins.
    #[allow(clippy::type_complexity)] // private, one caller
    fn absorb_trial(
        &self,
        chart: u32,
        faces_of_chart: &[u32],
        allowed: Option<&HashSet<u32>>,
        plain: &Options,
        solved: &HashMap<Vec<u32>, (IslandReport, Vec<[[f64; 2]; 3]>)>,
        share: Share,
    ) -> Result<Option<(Vec<u32>, Vec<IslandReport>, Vec<[[f64; 2]; 3]>, HashSet<u32>, Vec<Timings>)>, MeshError> {
        let passing = |done: &HashMap<u32, (IslandReport, bool)>, l: u32| done.get(&l).is_some_and(|d| d.1);
        let centroid = |f: u32| {
            let [p, q, r] = self.faces[f as usize].map(|v| self.positions[v as usize]);
            [(p[0] + q[0] + r[0]) / 3.0, (p[1] + q[1] + r[1]) / 3.0, (p[2] + q[2] + r[2]) / 3.0]
        };
        let takes = |l: u32| l != chart && passing(&self.done, l) && allowed.is_none_or(|a| a.contains(&l));
        // Mean normal of every neighbour that may take faces (the proxy of
        // Variational Shape Approximation, as in the split).
        let mut proxy: HashMap<u32, [f64; 3]> = HashMap::new();
        if share == Share::Normals {
            for &f in faces_of_chart {
                for g in self.neighbours[f as usize].iter().flatten() {
                    let l = self.label[*g as usize];
                    if takes(l) && !proxy.contains_key(&l) {
                        let mut sum = [0.0; 3];
                        // Summed in face order, so the proxy does not depend on hashing.
                        for &h in &self.done[&l].0.faces {
                            for k in 0..3 {
                                sum[k] += self.areas[h as usize] * self.normals[h as usize][k];
                            }
                        }
                        proxy.insert(l, normalized(sum));
                    }
                }
            }
        }
        // Nearest: the distance over the chart from the shared border,
        // centroid to centroid. Normals: the L^{2,1} cost a_f·|n_f − p|² of
        // the face against the neighbour's proxy.
        let key = |d: f64, from: u32, f: u32, l: u32| match share {
            Share::Nearest => d + length(sub(centroid(f), centroid(from))),
            Share::Normals => {
                let e = sub(self.normals[f as usize], proxy[&l]);
                self.areas[f as usize] * dot(e, e)
            }
        };
        // A heap of (key bits, face, label): ties break by face, then label.
        let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
        for &f in faces_of_chart {
            for g in self.neighbours[f as usize].iter().flatten() {
                let l = self.label[*g as usize];
                if takes(l) {
                    heap.push(Reverse((key(0.0, *g, f, l).to_bits(), f, l)));
                }
            }
        }
        let mut to: HashMap<u32, u32> = HashMap::with_capacity(faces_of_chart.len());
        while let Some(Reverse((d, f, l))) = heap.pop() {
            if to.contains_key(&f) {
                continue;
            }
            for &m in self.groups.members(f) {
                to.insert(m, l);
            }
            let d = f64::from_bits(d);
            for &m in self.groups.members(f) {
                for g in self.neighbours[m as usize].iter().flatten() {
                    if self.label[*g as usize] == chart && !to.contains_key(g) {
                        heap.push(Reverse((key(d, m, *g, l).to_bits(), *g, l)));
                    }
                }
            }
        }
        if to.len() != faces_of_chart.len() {
            return Ok(None);
        }
        let mut receivers: Vec<u32> = to.values().copied().collect();
        receivers.sort_unstable();
        receivers.dedup();
        let mut trial = self.label.clone();
        for (&f, &l) in &to {
            trial[f as usize] = l;
        }
        let mut trial_uv = self.uv.clone();
        let mut known = Vec::new();
        let mut active: Vec<u32> = Vec::new();
        for l in &receivers {
            let mut grown: Vec<u32> =
                self.done[l].0.faces.iter().copied().chain(to.iter().filter(|(_, &x)| x == *l).map(|(&f, _)| f)).collect();
            grown.sort_unstable();
            match solved.get(&grown) {
                Some((report, uv)) => {
                    for (&f, t) in report.faces.iter().zip(uv) {
                        trial_uv[f as usize] = *t;
                    }
                    known.push(report.clone());
                }
                None => active.extend_from_slice(&grown),
            }
        }
        active.sort_unstable();
        let mut reports = if active.is_empty() {
            Vec::new()
        } else {
            let seams = border_seams(self.faces, &trial, self.user_seams);
            solve_charts(self.positions, self.faces, &active, &seams, self.pins, plain, &mut trial_uv, &mut Vec::new(), self.face_group)?
        };
        let timings: Vec<Timings> = reports.iter().map(|r| r.timings).collect();
        reports.extend(known);
        let grown = |l: u32| self.done[&l].0.faces.len() + to.values().filter(|&&x| x == l).count();
        let mut failing = HashSet::new();
        let mut seen = HashSet::new();
        for r in &reports {
            let l = trial[r.faces[0] as usize];
            // A grown chart that comes back in pieces is no grown chart.
            if !seen.insert(l) || r.faces.len() != grown(l) || !chart_passes(r, &trial_uv, self.faces, &self.bound) {
                failing.insert(l);
            }
        }
        if reports.len() != receivers.len() && failing.is_empty() {
            failing.extend(receivers.iter().copied());
        }
        Ok(Some((trial, reports, trial_uv, failing, timings)))
    }
}

/// Scales one chart's UVs about their centroid so that its UV area equals its
/// surface area. Each chart's solve leaves it at its own scale (a start map's,
/// a few iterations from the isometric fixed point); packing equalises texel
/// density the same way, and the §3.2 area distortion of the whole map then
/// measures shape, not the charts' arbitrary scales. A uniform scale changes
/// no chart's L², flips or overlaps.
fn match_surface_area(positions: &[[f64; 3]], faces: &[[u32; 3]], chart: &[u32], uv: &mut [[[f64; 2]; 3]]) {
    let mut area3 = 0.0;
    let mut area2 = 0.0;
    let mut centroid = [0.0; 2];
    for &f in chart {
        let [a, b, c] = faces[f as usize].map(|v| positions[v as usize]);
        area3 += crate::mesh::geometry::area_3d(a, b, c);
        let t = uv[f as usize];
        area2 += crate::mesh::geometry::signed_area_2d(t[0], t[1], t[2]);
        for p in t {
            centroid[0] += p[0];
            centroid[1] += p[1];
        }
    }
    let n = (3 * chart.len()) as f64;
    centroid = [centroid[0] / n, centroid[1] / n];
    let scale = (area3 / area2).sqrt();
    if !(scale.is_finite() && scale > 0.0) {
        return;
    }
    for &f in chart {
        for p in uv[f as usize].iter_mut() {
            *p = [centroid[0] + scale * (p[0] - centroid[0]), centroid[1] + scale * (p[1] - centroid[1])];
        }
    }
}

/// Lays the unpinned charts out side by side in rows (tallest first), to the
/// right of any pinned ones, so that the map is usable without a packer;
/// Blender's packer (`bpy.ops.uv.pack_islands`) packs them tighter. A
/// translation changes no chart's distortion.
fn shelve(charts: &[(IslandReport, bool)], uv: &mut [[[f64; 2]; 3]]) {
    let bounds = |r: &IslandReport, uv: &[[[f64; 2]; 3]]| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in r.faces.iter().flat_map(|&f| uv[f as usize]) {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    };
    let pinned_right = charts.iter().filter(|(r, _)| r.pins > 0).map(|(r, _)| bounds(r, uv).1[0]).fold(f64::NEG_INFINITY, f64::max);
    let mut free: Vec<(&IslandReport, [f64; 2], [f64; 2])> = charts
        .iter()
        .filter(|(r, _)| r.error.is_none() && r.pins == 0)
        .map(|(r, _)| {
            let (lo, hi) = bounds(r, uv);
            (r, lo, hi)
        })
        .filter(|(_, lo, hi)| lo.iter().chain(hi).all(|x| x.is_finite()))
        .collect();
    if free.is_empty() {
        return;
    }
    free.sort_by(|a, b| (b.2[1] - b.1[1]).partial_cmp(&(a.2[1] - a.1[1])).unwrap().then(a.0.faces[0].cmp(&b.0.faces[0])));
    let area: f64 = free.iter().map(|(_, lo, hi)| (hi[0] - lo[0]) * (hi[1] - lo[1])).sum();
    let gap = 0.02 * area.sqrt();
    let width = (1.2 * area.sqrt()).max(free.iter().map(|(_, lo, hi)| hi[0] - lo[0]).fold(0.0, f64::max));
    let x0 = if pinned_right.is_finite() { pinned_right + gap } else { 0.0 };
    let (mut x, mut y, mut row_height) = (x0, 0.0, 0.0);
    for (r, lo, hi) in free {
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if x > x0 && x + w > x0 + width {
            x = x0;
            y += row_height + gap;
            row_height = 0.0;
        }
        let shift = [x - lo[0], y - lo[1]];
        for &f in &r.faces {
            for p in uv[f as usize].iter_mut() {
                *p = [p[0] + shift[0], p[1] + shift[1]];
            }
        }
        x += w + gap;
        row_height = f64::max(row_height, h);
    }
}

/// Unwraps `faces` (F×3 over `positions` V×3, the user's `seams` S×2 and
/// `pins` held exactly) with ARAP++ as charts that each meet `bound`: L²
/// stretch at most `bound.l2_stretch`, no flipped face, not mirrored, and no
/// overlap (a chart's UV boundary never crosses itself, so its map is
/// one-to-one). Closed and higher-genus charts are cut by the automatic cut
/// (`options.auto_cut` is implied). `face_group` (F,), if given, keeps faces
/// with the same id in one chart: pass the polygon each triangle comes from.
///
/// Returns `Err` for the input no chart could survive, as [`unwrap`] does.
pub fn unwrap_charts(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
    bound: &ChartBound,
    face_group: Option<&[u32]>,
) -> Result<Charts, MeshError> {
    let start = Instant::now();
    bound.validate()?;
    let groups = Groups::new(face_group, faces.len())?;
    let (normals, areas) = face_frames(positions, faces);
    let user: HashSet<(u32, u32)> = seams.iter().map(|s| edge_key(s[0], s[1])).collect();
    let neighbours = face_neighbours(faces, &user);
    let mut search = Search {
        positions,
        faces,
        user_seams: seams,
        pins,
        options,
        bound: *bound,
        normals,
        areas,
        neighbours,
        groups,
        face_group,
        label: vec![0; faces.len()],
        uv: vec![[[0.0; 2]; 3]; faces.len()],
        done: HashMap::new(),
        refused: HashSet::new(),
        duplicates: Vec::new(),
        next_label: 0,
        timings: Timings::default(),
        defect: vertex_defects(positions, faces),
        valence: {
            let mut valence = vec![0u32; positions.len()];
            for face in faces {
                for &v in face {
                    valence[v as usize] += 1;
                }
            }
            valence
        },
    };
    search.split_until_bounded()?;
    for _ in 0..bound.merge_rounds {
        if search.merge_round()? == 0 && search.untried_pairs() == 0 {
            break;
        }
    }
    // Then dissolving charts into their neighbours, once: a second round
    // dissolved none on the real models and cost as much as the first.
    if bound.merge_rounds > 0 {
        search.absorb_round()?;
    }

    // Charts in order of their first face, as unwrap orders islands.
    let mut charts: Vec<(IslandReport, bool)> = search.done.into_values().collect();
    charts.sort_by_key(|(r, _)| r.faces[0]);
    let mut face_chart = vec![0u32; faces.len()];
    for (k, (r, _)) in charts.iter().enumerate() {
        for &f in &r.faces {
            face_chart[f as usize] = k as u32;
        }
    }
    let borders = border_seams(faces, &face_chart, &[]);
    let mut added: Vec<[u32; 2]> = borders.into_iter().filter(|s| !user.contains(&edge_key(s[0], s[1]))).collect();
    for (r, _) in &charts {
        added.extend(r.auto_seams.iter().map(|s| [s[0].min(s[1]), s[0].max(s[1])]));
    }
    added.sort_unstable();
    added.dedup();
    let seam_length = added.iter().map(|s| length(sub(positions[s[0] as usize], positions[s[1] as usize]))).sum();

    let mut uv = search.uv;
    for (r, _) in charts.iter().filter(|(r, _)| r.error.is_none() && r.pins == 0) {
        match_surface_area(positions, faces, &r.faces, &mut uv);
    }
    shelve(&charts, &mut uv);
    for (r, _) in charts.iter().filter(|(r, _)| r.error.is_some()) {
        for &f in &r.faces {
            uv[f as usize] = [[0.0; 2]; 3];
        }
    }
    let failed = charts.iter().filter(|(_, passes)| !passes).count();
    // Scaled and laid out since their solve: their crossings are counted on the final map.
    let islands = charts.into_iter().map(|(r, _)| IslandReport { overlaps: None, ..r }).collect();
    let mut duplicate_faces = search.duplicates;
    duplicate_faces.sort_unstable();
    let unwrap = crate::pipeline::unwrap::assemble(positions, faces, uv, islands, duplicate_faces, search.timings, start)?;
    Ok(Charts { unwrap, face_chart, seams: added, seam_length, failed })
}

/// Most splits spent on one automatically cut island whose map overlaps
/// itself; what is still overlapping after them is returned as it is (and
/// reported by the overlap count).
const MEND_SPLITS: usize = 8;

/// Two boundary edges (input vertex ids) of one island's map that cross, if
/// its UV boundary crosses itself.
fn island_crossing(report: &IslandReport, faces: &[[u32; 3]], uv: &[[[f64; 2]; 3]]) -> Option<[[u32; 2]; 2]> {
    let chart_faces: Vec<[u32; 3]> = report.faces.iter().map(|&f| faces[f as usize]).collect();
    let chart_uv: Vec<[[f64; 2]; 3]> = report.faces.iter().map(|&f| uv[f as usize]).collect();
    overlaps(&chart_faces, &chart_uv).ok().and_then(|o| o.overlapping.first().map(|x| x.example_edges))
}

fn island_overlaps(report: &IslandReport, faces: &[[u32; 3]], uv: &[[[f64; 2]; 3]]) -> bool {
    island_crossing(report, faces, uv).is_some()
}

/// Splits a connected chart in two between two seed faces: every face joins
/// the seed nearer to it over the chart's faces (centroid to centroid), so
/// both halves are connected and the border runs half-way between the seeds.
/// A face takes the rest of its group along. Returns the faces of the half
/// around `b` (empty if the seeds are in one group).
#[allow(clippy::too_many_arguments)] // private, one caller
fn split_between(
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
                    let step = length(sub(centroid(*g), centroid(m)));
                    heap.push(Reverse(((d + step).to_bits(), *g, r)));
                }
            }
        }
    }
    chart.iter().copied().filter(|f| region.get(f).is_some_and(|x| x.1 == 1)).collect()
}

/// The face of `chart` (the smallest id) that has the edge `e`.
fn face_with_edge(chart: &[u32], faces: &[[u32; 3]], e: [u32; 2]) -> Option<u32> {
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
                        piece.auto_seam_length += length(sub(positions[key.0 as usize], positions[key.1 as usize]));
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
