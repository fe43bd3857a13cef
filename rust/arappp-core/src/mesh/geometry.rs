//! Intrinsic triangle geometry from edge lengths: lengths, angles, areas, and
//! the intrinsic mollification that makes zero-area and needle triangles safe.
//!
//! Everything the local phase (§4.2) and the weights (§3.1) need is intrinsic,
//! so the core works on corner-indexed edge lengths rather than positions:
//! `lengths[f][c]` is the length of the edge of face `f` opposite corner `c`.

use glam::{DVec2, DVec3};

/// Relative margin δ of [`mollify`]: every triangle is made to satisfy
/// `l_a + l_b ≥ l_c + δ·mean_edge_length`. Small enough that meshes without
/// degenerate triangles are untouched (ε = 0), large enough to keep angles
/// and cotangents finite.
pub const MOLLIFY_DELTA: f64 = 1e-4;

/// Edge lengths per face corner, F×3: `[f][c]` = |x_{c+1} − x_{c+2}|.
pub fn corner_lengths(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    faces
        .iter()
        .map(|f| {
            let p = f.map(|v| positions[v as usize]);
            [distance3(p[1], p[2]), distance3(p[2], p[0]), distance3(p[0], p[1])]
        })
        .collect()
}

/// Intrinsic mollification (Sharp and Crane 2020, "A Laplacian for
/// Nonmanifold Triangle Meshes", §4.5): adds one ε to every edge length so
/// that every triangle satisfies the triangle inequality with margin
/// `MOLLIFY_DELTA · mean edge length`. Adding the same ε everywhere keeps the
/// lengths of shared edges consistent between their two faces.
/// Returns ε (0 when no triangle needed it).
pub fn mollify(lengths: &mut [[f64; 3]]) -> f64 {
    if lengths.is_empty() {
        return 0.0;
    }
    let mean = lengths.iter().map(|l| l[0] + l[1] + l[2]).sum::<f64>() / (3.0 * lengths.len() as f64);
    let delta = MOLLIFY_DELTA * mean.max(f64::MIN_POSITIVE);
    let eps = lengths
        .iter()
        .map(|l| (0..3).map(|c| delta - (l[(c + 1) % 3] + l[(c + 2) % 3] - l[c])).fold(0.0f64, f64::max))
        .fold(0.0f64, f64::max);
    if eps > 0.0 {
        for l in lengths.iter_mut() {
            for x in l.iter_mut() {
                *x += eps;
            }
        }
    }
    eps
}

/// Interior angles of a triangle with side lengths `l` (law of cosines),
/// `[c]` is the angle at corner `c`, opposite `l[c]`.
#[inline]
pub fn triangle_angles(l: [f64; 3]) -> [f64; 3] {
    let angle = |a: f64, b: f64, c: f64| {
        // angle opposite a
        let cos = (b * b + c * c - a * a) / (2.0 * b * c);
        cos.clamp(-1.0, 1.0).acos()
    };
    [angle(l[0], l[1], l[2]), angle(l[1], l[2], l[0]), angle(l[2], l[0], l[1])]
}

/// Corner angles of every face, F×3.
pub fn corner_angles(lengths: &[[f64; 3]]) -> Vec<[f64; 3]> {
    lengths.iter().map(|&l| triangle_angles(l)).collect()
}

/// Triangle area from side lengths (Kahan's numerically stable Heron).
#[inline]
pub fn triangle_area(l: [f64; 3]) -> f64 {
    let mut s = l;
    s.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
    let (a, b, c) = (s[0], s[1], s[2]);
    let p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    0.25 * p.max(0.0).sqrt()
}

/// Area of a 3D triangle.
#[inline]
pub fn area_3d(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let a = DVec3::from_array(a);
    0.5 * (DVec3::from_array(b) - a).cross(DVec3::from_array(c) - a).length()
}

/// A 3D triangle whose area is at most this fraction of its mesh's total
/// area counts as zero-area (collinear or coincident corners).
pub const ZERO_AREA_RELATIVE: f64 = 1e-12;

/// Faces of `faces` (F×3) over `positions` (V×3) with zero 3D area, by
/// [`ZERO_AREA_RELATIVE`], increasing.
pub fn zero_area_faces(positions: &[[f64; 3]], faces: &[[u32; 3]]) -> Vec<usize> {
    let area: Vec<f64> =
        faces.iter().map(|f| area_3d(positions[f[0] as usize], positions[f[1] as usize], positions[f[2] as usize])).collect();
    let floor = ZERO_AREA_RELATIVE * area.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    (0..faces.len()).filter(|&f| !(area[f] > floor)).collect()
}

/// Signed area of a 2D triangle (positive when counter-clockwise).
#[inline]
pub fn signed_area_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let a = DVec2::from_array(a);
    0.5 * (DVec2::from_array(b) - a).perp_dot(DVec2::from_array(c) - a)
}

// Small vectors as the core stores them ([f64; 3] positions, [f64; 2] UVs), on glam: the one set of
// vector helpers of the crate, so every module computes a difference, a dot or a cross the same way.

/// `a − b`.
#[inline]
pub fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    (DVec3::from_array(a) - DVec3::from_array(b)).to_array()
}

/// `a · b`.
#[inline]
pub fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    DVec3::from_array(a).dot(DVec3::from_array(b))
}

/// `a × b`.
#[inline]
pub fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    DVec3::from_array(a).cross(DVec3::from_array(b)).to_array()
}

/// `|a|`.
#[inline]
pub fn length3(a: [f64; 3]) -> f64 {
    DVec3::from_array(a).length()
}

/// `|a − b|`.
#[inline]
pub fn distance3(a: [f64; 3], b: [f64; 3]) -> f64 {
    DVec3::from_array(a).distance(DVec3::from_array(b))
}

/// `a / |a|`, or +z for the zero vector (a face with no normal still gets a direction).
#[inline]
pub fn unit3_or_z(a: [f64; 3]) -> [f64; 3] {
    let (v, l) = (DVec3::from_array(a), length3(a));
    if l > 0.0 {
        (v / l).to_array()
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// `a − b` in the plane.
#[inline]
pub fn sub2(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    (DVec2::from_array(a) - DVec2::from_array(b)).to_array()
}

/// `a · b` in the plane.
#[inline]
pub fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    DVec2::from_array(a).dot(DVec2::from_array(b))
}

/// Angle defect 2π − Σ angles of every interior vertex (0 on the boundary),
/// from corner angles.
pub fn angle_defects(vertex_count: usize, faces: &[[u32; 3]], angles: &[[f64; 3]], is_boundary: &[bool]) -> Vec<f64> {
    let mut sum = vec![0.0; vertex_count];
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            sum[face[c] as usize] += angles[f][c];
        }
    }
    sum.iter().zip(is_boundary).map(|(&s, &b)| if b { 0.0 } else { 2.0 * std::f64::consts::PI - s }).collect()
}
