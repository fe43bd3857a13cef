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

pub fn parse_off(text: &str) -> Result<MeshData, String> {
    // Comments may follow '#'; the header may share a line with the counts.
    let mut tokens = text.lines().flat_map(|l| l.split('#').next().unwrap_or("").split_whitespace());
    let head = tokens.next().ok_or("empty file")?;
    let first_count = if head == "OFF" {
        tokens.next().ok_or("missing counts")?
    } else if let Some(rest) = head.strip_prefix("OFF") {
        rest
    } else {
        return Err("not an OFF file".into());
    };
    let mut num = |what: &str| -> Result<f64, String> {
        tokens
            .next()
            .ok_or(format!("unexpected end of file reading {what}"))?
            .parse::<f64>()
            .map_err(|_| format!("bad number reading {what}"))
    };
    let nv: usize = first_count.parse().map_err(|_| "bad vertex count")?;
    let nf = num("face count")? as usize;
    let _ne = num("edge count")?;
    let mut positions = Vec::with_capacity(nv);
    for _ in 0..nv {
        positions.push([num("vertex")?, num("vertex")?, num("vertex")?]);
    }
    let mut faces = Vec::with_capacity(nf);
    for _ in 0..nf {
        let k = num("face size")? as usize;
        let vs: Vec<u32> = (0..k).map(|_| num("face index").map(|x| x as u32)).collect::<Result<_, _>>()?;
        if k < 3 {
            return Err("face with fewer than 3 vertices".into());
        }
        for t in 1..k - 1 {
            faces.push([vs[0], vs[t], vs[t + 1]]);
        }
    }
    Ok(MeshData { positions, faces, corner_uv: None })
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
    let line = text.lines().nth(2).unwrap_or("");
    let ids: Vec<u32> = line
        .split_whitespace()
        .map(|t| t.parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{}: bad seam index", path.display()))?;
    if ids.len() % 2 != 0 {
        return Err(format!("{}: odd number of seam vertex ids", path.display()));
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
}
