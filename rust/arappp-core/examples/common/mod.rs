//! What the examples that measure every shared mesh share: the list of those meshes.

use std::path::PathBuf;

/// ../shared/meshes, and every OFF and OBJ file in it and then in its `real/`, each folder sorted by name
/// (none when ../shared is not beside the checkout).
pub fn shared_mesh_paths() -> (PathBuf, Vec<PathBuf>) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    let mut paths = Vec::new();
    for d in [dir.clone(), dir.join("real")] {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        let mut ps: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| matches!(p.extension().and_then(|e| e.to_str()), Some("off" | "obj")))
            .collect();
        ps.sort();
        paths.extend(ps);
    }
    (dir, paths)
}
