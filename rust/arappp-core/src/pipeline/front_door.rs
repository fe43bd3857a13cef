//! The one front door, [`unwrap`]: islands solved by [`crate::pipeline::unwrap`],
//! then overlapping automatic cuts extended by [`crate::pipeline::charts`].
//! It sits above both so that Auto Seams, which solves charts through the
//! island pipeline, and the mending, which Auto Seams' charts need not, form
//! no import circle (docs/DESIGN.md, "Layers").

use crate::error::MeshError;
use crate::global::system::Pin;
use crate::pipeline::charts::mend::mend_overlaps;
use crate::pipeline::options::Options;
use crate::pipeline::unwrap::{finish, solve_islands, Unwrap};

/// Unwraps `faces` (F×3 over `positions` V×3, cut along `seams` S×2 of
/// vertex ids) with ARAP++, holding `pins` exactly.
///
/// Returns `Err` only for input that no island could survive: invalid
/// options, an out-of-range face index, an empty mesh, a seam that is not an edge, an invalid pin (out of range, on no
/// face, non-finite, or the same vertex pinned to two UVs). An island that
/// fails is reported in [`Unwrap::islands`] and never blocks the others.
/// Faces on the same three vertices ([`Unwrap::duplicate_faces`]) are
/// islands of one face each; a face that repeats a vertex is an island of
/// its own that fails with [`MeshError::RepeatedVertexInFace`], and the faces
/// around a vertex with a non-finite coordinate fail together with
/// [`MeshError::NonFiniteCoordinate`], the rest of the mesh unwrapped.
///
/// With `options.auto_cut`, an island whose automatically cut disk maps onto
/// itself (its UV boundary crosses itself) has its cut extended: it comes
/// back as a few charts that do not, or as it was when a bounded number of
/// tries finds none (see `crate::pipeline::charts::mend_overlaps`).
pub fn unwrap(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
) -> Result<Unwrap, MeshError> {
    unwrap_grouped(positions, faces, seams, pins, options, None)
}

/// [`unwrap`] for triangles cut from polygons: `face_group` (F,), if given,
/// keeps faces with the same id (the polygon each triangle comes from) in
/// one part when an overlapping automatic cut is extended, and the automatic
/// cut runs along polygon edges, so no polygon has corners in two charts or
/// on two sides of a cut. Without `options.auto_cut` it changes nothing.
pub fn unwrap_grouped(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    seams: &[[u32; 2]],
    pins: &[Pin],
    options: &Options,
    face_group: Option<&[u32]>,
) -> Result<Unwrap, MeshError> {
    if let Some(g) = face_group.filter(|g| g.len() != faces.len()) {
        return Err(MeshError::ShapeMismatch(format!("{} faces but {} face groups", faces.len(), g.len())));
    }
    let mut solved = solve_islands(positions, faces, seams, pins, options, face_group)?;
    if options.auto_cut {
        let islands = std::mem::take(&mut solved.islands);
        solved.islands = mend_overlaps(positions, faces, seams, pins, options, face_group, &mut solved.corner_uv, islands)?;
    }
    finish(positions, faces, solved)
}
