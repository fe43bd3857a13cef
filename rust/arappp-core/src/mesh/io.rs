//! Minimal OBJ and OFF reading and OBJ writing, for the example, tests and
//! benchmarks. Polygons are fan-triangulated; OBJ `vt` entries are read when
//! every face corner has one.

use std::fmt::Write as _;
use std::path::Path;

/// A triangle mesh as read from a file.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub positions: Vec<[f64; 3]>,
    pub faces: Vec<[u32; 3]>,
    /// Per-corner texture coordinates from the file, if it had them.
    pub corner_uv: Option<Vec<[[f64; 2]; 3]>>,
}

/// Reads `.obj` or `.off` by extension.
pub fn read_mesh(path: &Path) -> Result<MeshData, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "obj" => parse_obj(&text),
        "off" => parse_off(&text),
        // The path is added once, below, for every error of this function.
        _ => Err("unknown mesh format (expected .obj or .off)".to_string()),
    }
    .map_err(|e| format!("{}: {e}", path.display()))
}

fn parse_index(tok: &str, count: usize, line: usize) -> Result<u32, String> {
    let i: i64 = tok.parse().map_err(|_| format!("line {line}: bad index {tok:?}"))?;
    let resolved = if i < 0 { count as i64 + i } else { i - 1 };
    if resolved < 0 {
        return Err(format!("line {line}: index {i} out of range"));
    }
    Ok(resolved as u32)
}

pub fn parse_obj(text: &str) -> Result<MeshData, String> {
    let mut positions = Vec::new();
    let mut texcoords: Vec<[f64; 2]> = Vec::new();
    let mut faces = Vec::new();
    let mut corner_vt: Vec<[Option<u32>; 3]> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let mut it = raw.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> =
                    it.take(3).map(|t| t.parse::<f64>()).collect::<Result<_, _>>().map_err(|_| format!("line {line}: bad vertex"))?;
                if c.len() != 3 {
                    return Err(format!("line {line}: vertex needs 3 coordinates"));
                }
                positions.push([c[0], c[1], c[2]]);
            }
            Some("vt") => {
                let c: Vec<f64> = it
                    .take(2)
                    .map(|t| t.parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("line {line}: bad texture coordinate"))?;
                if c.len() != 2 {
                    return Err(format!("line {line}: vt needs 2 coordinates"));
                }
                texcoords.push([c[0], c[1]]);
            }
            Some("f") => {
                let mut vs = Vec::new();
                let mut ts = Vec::new();
                for tok in it {
                    let mut parts = tok.split('/');
                    vs.push(parse_index(parts.next().unwrap_or(""), positions.len(), line)?);
                    ts.push(match parts.next() {
                        Some(t) if !t.is_empty() => Some(parse_index(t, texcoords.len(), line)?),
                        _ => None,
                    });
                }
                if vs.len() < 3 {
                    return Err(format!("line {line}: face with fewer than 3 vertices"));
                }
                for k in 1..vs.len() - 1 {
                    faces.push([vs[0], vs[k], vs[k + 1]]);
                    corner_vt.push([ts[0], ts[k], ts[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let corner_uv = if !faces.is_empty() && corner_vt.iter().all(|c| c.iter().all(|t| t.is_some_and(|t| (t as usize) < texcoords.len()))) {
        Some(corner_vt.iter().map(|c| c.map(|t| texcoords[t.unwrap() as usize])).collect())
    } else {
        None
    };
    Ok(MeshData { positions, faces, corner_uv })
}

/// A parse error of a mesh or seam file, with the 1-based line it is on when
/// there is one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileError {
    pub line: Option<usize>,
    pub message: String,
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(line) => write!(f, "line {line}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

fn file_error(line: usize, message: String) -> FileError {
    FileError { line: Some(line), message }
}

/// The polygons of an OFF file as written, before triangulation: face `f`
/// has the corners `corners[face_start[f]..face_start[f + 1]]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OffPolygons {
    pub positions: Vec<[f64; 3]>,
    pub face_start: Vec<u32>,
    pub corners: Vec<u32>,
}

impl OffPolygons {
    /// The mesh with every polygon fan-triangulated from its first corner.
    pub fn into_triangles(self) -> MeshData {
        let mut faces = Vec::with_capacity(self.corners.len());
        for w in self.face_start.windows(2) {
            let vs = &self.corners[w[0] as usize..w[1] as usize];
            faces.extend((1..vs.len() - 1).map(|t| [vs[0], vs[t], vs[t + 1]]));
        }
        MeshData { positions: self.positions, faces, corner_uv: None }
    }
}

/// Tokens of an OFF file with their line, remembering the last line read so
/// that "the file ends early" can say where.
struct OffTokens<I> {
    inner: I,
    last_line: usize,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> OffTokens<I> {
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), FileError> {
        match self.inner.next() {
            Some((line, t)) => {
                self.last_line = line;
                Ok((line, t))
            }
            None => Err(file_error(self.last_line, format!("malformed OFF file: it ends before {what}"))),
        }
    }
}

/// Reads OFF text keeping its polygons. Comments may follow '#'; the header may
/// share a line with the counts ("OFF 8 6 0" or "OFF8 6 0"). Every error names
/// the line; a face with fewer than 3 corners or a vertex id out of range is
/// one, so no caller meets a face it cannot index.
pub fn parse_off_polygons(text: &str) -> Result<OffPolygons, FileError> {
    let not_off = || FileError { line: None, message: "not an OFF file (no OFF header)".to_string() };
    let mut all = text.lines().enumerate().flat_map(|(n, l)| l.split('#').next().unwrap_or("").split_whitespace().map(move |t| (n + 1, t)));
    let (head_line, head) = all.next().ok_or_else(not_off)?;
    let pending = match head.strip_prefix("OFF") {
        Some("") => None,
        Some(rest) => Some((head_line, rest)),
        None => return Err(not_off()),
    };
    let mut tokens = OffTokens { inner: pending.into_iter().chain(all), last_line: head_line };
    let mut next = |what: &str| tokens.next(what);
    fn count(line: usize, t: &str, what: &str) -> Result<usize, FileError> {
        t.parse::<usize>().map_err(|_| file_error(line, format!("malformed OFF file: {what} {t:?} is not a count")))
    }
    let (l, t) = next("the vertex count")?;
    let nv = count(l, t, "vertex count")?;
    let (l, t) = next("the face count")?;
    let nf = count(l, t, "face count")?;
    let (l, t) = next("the edge count")?;
    count(l, t, "edge count")?;
    let mut positions = Vec::with_capacity(nv.min(1 << 24));
    for v in 0..nv {
        let mut p = [0.0; 3];
        for (k, c) in p.iter_mut().enumerate() {
            let (l, t) = next(&format!("coordinate {} of vertex {v} ({nv} vertices declared)", k + 1))?;
            *c = t
                .parse::<f64>()
                .map_err(|_| file_error(l, format!("malformed OFF file: coordinate {t:?} of vertex {v} is not a number")))?;
        }
        positions.push(p);
    }
    let mut face_start = Vec::with_capacity(nf.min(1 << 24) + 1);
    face_start.push(0u32);
    let mut corners = Vec::with_capacity(3 * nf.min(1 << 24));
    for f in 0..nf {
        let (l, t) = next(&format!("face {f} ({nf} faces declared)"))?;
        let k = count(l, t, &format!("corner count of face {f}"))?;
        if k < 3 {
            return Err(file_error(l, format!("malformed OFF file: face {f} has {k} corners; a face needs 3 or more")));
        }
        for _ in 0..k {
            let (l, t) = next(&format!("the last corner of face {f}"))?;
            let v = t.parse::<usize>().ok().filter(|&v| v < nv).ok_or_else(|| {
                file_error(l, format!("malformed OFF file: face {f} uses vertex {t:?}, but the file has vertices 0 to {}", nv as i64 - 1))
            })?;
            corners.push(v as u32);
        }
        face_start.push(corners.len() as u32);
    }
    Ok(OffPolygons { positions, face_start, corners })
}

/// Reads OFF text, polygons fan-triangulated from their first corner.
pub fn parse_off(text: &str) -> Result<MeshData, String> {
    let off = parse_off_polygons(text).map_err(|e| e.to_string())?;
    Ok(off.into_triangles())
}

/// Writes `v`, `vt` and `f v/vt` lines, faces in input order, one `vt` per face corner.
pub fn write_obj(path: &Path, positions: &[[f64; 3]], faces: &[[u32; 3]], corner_uv: &[[[f64; 2]; 3]]) -> std::io::Result<()> {
    let mut s = String::with_capacity(64 * (positions.len() + 4 * faces.len()));
    s.push_str("# written by arappp-core\n");
    for p in positions {
        let _ = writeln!(s, "v {} {} {}", p[0], p[1], p[2]);
    }
    for c in corner_uv {
        for uv in c {
            let _ = writeln!(s, "vt {} {}", uv[0], uv[1]);
        }
    }
    for (f, face) in faces.iter().enumerate() {
        let t = 3 * f + 1;
        let _ = writeln!(s, "f {}/{} {}/{} {}/{}", face[0] + 1, t, face[1] + 1, t + 1, face[2] + 1, t + 2);
    }
    std::fs::write(path, s)
}

/// Reads a CGAL `.selection.txt` seam file: line 3 holds seam edges as
/// consecutive pairs of 0-based vertex ids.
pub fn read_seams(path: &Path) -> Result<Vec<[u32; 2]>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_seams(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The seam edges of the text of a CGAL `.selection.txt` file (line 1 holds
/// selected vertices, line 2 selected faces, line 3 edges as pairs of 0-based
/// vertex ids). A file of fewer than three lines has no seams.
pub fn parse_seams(text: &str) -> Result<Vec<[u32; 2]>, FileError> {
    let line = text.lines().nth(2).unwrap_or("");
    let ids: Vec<u32> = line
        .split_whitespace()
        .map(|t| t.parse::<u32>().map_err(|_| file_error(3, format!("seam vertex id {t:?} is not a vertex id"))))
        .collect::<Result<_, _>>()?;
    if ids.len() % 2 != 0 {
        return Err(file_error(3, format!("an odd number ({}) of seam vertex ids; edges are pairs", ids.len())));
    }
    Ok(ids.chunks(2).map(|c| [c[0], c[1]]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_format_names_the_path_once() {
        let path = std::env::temp_dir().join(format!("arappp-io-{}.ply", std::process::id()));
        std::fs::write(&path, "ply\n").unwrap();
        let err = read_mesh(&path).expect_err("a .ply is refused");
        std::fs::remove_file(&path).ok();
        assert_eq!(err.matches(&*path.display().to_string()).count(), 1, "{err}");
    }

    #[test]
    fn off_errors_name_their_line() {
        let err = parse_off_polygons("OFF\n3 1 0\n0 0 0\n1 0 0\n0 x 0\n3 0 1 2\n").unwrap_err();
        assert_eq!(err.line, Some(5), "{err}");
        let err = parse_off_polygons("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").unwrap_err();
        assert_eq!(err.line, Some(5), "{err}");
        assert!(err.message.contains("vertex \"3\""), "{err}");
        assert_eq!(parse_off_polygons("ply\n").unwrap_err().to_string(), "not an OFF file (no OFF header)");
        let quad = parse_off_polygons("OFF\n4 1 0\n0 0 0 1 0 0 1 1 0 0 1 0\n4 0 1 2 3\n").unwrap();
        assert_eq!((quad.face_start, quad.corners), (vec![0, 4], vec![0, 1, 2, 3]));
        assert_eq!(
            parse_off("OFF8 0 0\n").unwrap_err(),
            "line 1: malformed OFF file: it ends before coordinate 1 of vertex 0 (8 vertices declared)"
        );
    }
}
