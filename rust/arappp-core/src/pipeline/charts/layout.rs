//! Laying the charts out: each scaled to its surface area, then shelved in rows.

use crate::pipeline::unwrap::IslandReport;

/// Scales one chart's UVs about their centroid so that its UV area equals its
/// surface area. Each chart's solve leaves it at its own scale (a start map's,
/// a few iterations from the isometric fixed point); packing equalises texel
/// density the same way, and the §3.2 area distortion of the whole map then
/// measures shape, not the charts' arbitrary scales. A uniform scale changes
/// no chart's L², flips or overlaps.
pub(super) fn match_surface_area(positions: &[[f64; 3]], faces: &[[u32; 3]], chart: &[u32], uv: &mut [[[f64; 2]; 3]]) {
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
pub(super) fn shelve(charts: &[(IslandReport, bool)], uv: &mut [[[f64; 2]; 3]]) {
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
