//! Mesh topology: validation with typed errors, ordered (counter-clockwise)
//! 1-rings, boundary loops, connected components.
//!
//! Faces are `[u32; 3]` triangles, counter-clockwise seen from the outside.
//! The 1-ring of vertex `i` is stored CSR-style: spokes `j_0 .. j_{d-1}` in
//! counter-clockwise order, and for each spoke `t` the face between spoke `t`
//! and spoke `t+1` (`ring_faces`). An interior vertex has `d` faces (the last
//! one closes the ring back to `j_0`); a boundary vertex has `d - 1` and its
//! last `ring_faces` entry is [`NO_FACE`]. For a boundary vertex `j_0` is the
//! next vertex along its boundary loop and `j_{d-1}` the previous one.

use crate::error::MeshError;
use rayon::slice::ParallelSliceMut;

/// Marks "no face" in [`Topology::ring_faces`].
pub const NO_FACE: u32 = u32::MAX;

/// Combinatorial structure of a triangle mesh (paper §4.2 needs the ordered
/// 1-rings; §4.4 and §4.5 need the boundary loops).
#[derive(Debug, Clone)]
pub struct Topology {
    pub vertex_count: usize,
    pub face_count: usize,
    /// `ring_offsets[i]..ring_offsets[i+1]` indexes `ring_vertices` and `ring_faces`; length V+1.
    pub ring_offsets: Vec<u32>,
    /// Spokes of every ring, counter-clockwise.
    pub ring_vertices: Vec<u32>,
    /// Face between spoke t and spoke t+1 (cyclically), or [`NO_FACE`] after the last spoke of a boundary ring.
    pub ring_faces: Vec<u32>,
    /// True for vertices on a boundary loop.
    pub is_boundary: Vec<bool>,
    /// Boundary loops, each in the counter-clockwise order of the surface (interior on the left).
    pub boundary_loops: Vec<Vec<u32>>,
    /// Number of undirected edges.
    pub edge_count: usize,
    /// Connected component of every face (`0..component_count`).
    pub face_component: Vec<u32>,
    pub component_count: usize,
}

impl Topology {
    /// Builds and validates the topology of `faces` over `vertex_count` vertices.
    ///
    /// Errors: index out of range, a vertex repeated in a face, duplicate
    /// faces, non-manifold edges, inconsistent orientation, non-manifold
    /// (bow-tie) vertices. Unreferenced vertices are allowed here (their ring
    /// is empty); [`Topology::require_disk`] rejects them.
    pub fn new(vertex_count: usize, faces: &[[u32; 3]]) -> Result<Topology, MeshError> {
        if vertex_count == 0 || faces.is_empty() {
            return Err(MeshError::Empty { vertices: vertex_count, faces: faces.len() });
        }
        check_face_indices(vertex_count, faces)?;
        check_duplicate_faces(faces)?;
        let edges = edge_table(faces)?;
        let (ring_offsets, ring_vertices, ring_faces, is_boundary) = ordered_rings(vertex_count, faces)?;
        let boundary_loops = boundary_loops(&ring_offsets, &ring_vertices, &is_boundary);
        let (face_component, component_count) = face_components(vertex_count, faces);
        Ok(Topology {
            vertex_count,
            face_count: faces.len(),
            ring_offsets,
            ring_vertices,
            ring_faces,
            is_boundary,
            boundary_loops,
            edge_count: edges,
            face_component,
            component_count,
        })
    }

    /// Spokes of vertex `i`, counter-clockwise.
    #[inline]
    pub fn ring(&self, i: usize) -> &[u32] {
        &self.ring_vertices[self.ring_offsets[i] as usize..self.ring_offsets[i + 1] as usize]
    }

    /// Faces between consecutive spokes of vertex `i` (last is [`NO_FACE`] on a boundary).
    #[inline]
    pub fn ring_face_ids(&self, i: usize) -> &[u32] {
        &self.ring_faces[self.ring_offsets[i] as usize..self.ring_offsets[i + 1] as usize]
    }

    #[inline]
    pub fn degree(&self, i: usize) -> usize {
        (self.ring_offsets[i + 1] - self.ring_offsets[i]) as usize
    }

    /// Vertices used by at least one face.
    pub fn referenced_vertex_count(&self) -> usize {
        (0..self.vertex_count).filter(|&i| self.degree(i) > 0).count()
    }

    /// Euler characteristic V - E + F over the referenced vertices.
    pub fn euler_characteristic(&self) -> i64 {
        self.referenced_vertex_count() as i64 - self.edge_count as i64 + self.face_count as i64
    }

    /// Genus of a connected orientable surface: χ = 2 − 2g − b.
    pub fn genus(&self) -> i64 {
        (2 - self.euler_characteristic() - self.boundary_loops.len() as i64) / 2
    }

    /// Checks that the mesh is one disk-topology island: every vertex used,
    /// one component, one boundary loop, Euler characteristic 1.
    pub fn require_disk(&self) -> Result<(), MeshError> {
        self.require_single_surface()?;
        match self.boundary_loops.len() {
            0 => Err(MeshError::ClosedMesh { genus: self.genus() }),
            1 => self.require_genus_zero(),
            n => Err(MeshError::MultipleBoundaries { count: n, loop_lengths: self.boundary_loops.iter().map(|l| l.len()).collect() }),
        }
    }

    /// Like [`Topology::require_disk`] but allows several boundary loops
    /// (a genus-0 surface with holes, paper §4.5).
    pub fn require_genus_zero_with_boundary(&self) -> Result<(), MeshError> {
        self.require_single_surface()?;
        if self.boundary_loops.is_empty() {
            return Err(MeshError::ClosedMesh { genus: self.genus() });
        }
        self.require_genus_zero()
    }

    fn require_single_surface(&self) -> Result<(), MeshError> {
        if let Some(v) = (0..self.vertex_count).find(|&i| self.degree(i) == 0) {
            return Err(MeshError::UnreferencedVertex { vertex: v as u32 });
        }
        if self.component_count != 1 {
            return Err(MeshError::MultipleComponents { count: self.component_count });
        }
        Ok(())
    }

    fn require_genus_zero(&self) -> Result<(), MeshError> {
        if self.genus() != 0 {
            return Err(MeshError::NotADisk {
                euler: self.euler_characteristic(),
                boundaries: self.boundary_loops.len(),
                genus: self.genus(),
            });
        }
        Ok(())
    }
}

/// Rejects NaN and infinite coordinates.
pub fn check_positions(positions: &[[f64; 3]]) -> Result<(), MeshError> {
    match positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(v) => Err(MeshError::NonFiniteCoordinate { vertex: v, position: positions[v] }),
        None => Ok(()),
    }
}

/// Rejects out-of-range indices and faces that repeat a vertex.
pub fn check_face_indices(vertex_count: usize, faces: &[[u32; 3]]) -> Result<(), MeshError> {
    for (f, face) in faces.iter().enumerate() {
        for &v in face {
            if v as usize >= vertex_count {
                return Err(MeshError::IndexOutOfRange { face: f, index: v as i64, vertex_count });
            }
        }
        for c in 0..3 {
            if face[c] == face[(c + 1) % 3] {
                return Err(MeshError::RepeatedVertexInFace { face: f, vertex: face[c], corners: *face });
            }
        }
    }
    Ok(())
}

/// Every face as (its vertices sorted, its id), sorted: faces on the same
/// three vertices, in either orientation, end up side by side.
pub(crate) fn sorted_face_keys(faces: &[[u32; 3]]) -> Vec<([u32; 3], u32)> {
    let mut keyed: Vec<([u32; 3], u32)> = faces
        .iter()
        .enumerate()
        .map(|(f, face)| {
            let mut k = *face;
            k.sort_unstable();
            (k, f as u32)
        })
        .collect();
    // Keys are distinct (the face id is in them), so any sort gives this order.
    keyed.par_sort_unstable();
    keyed
}

/// Rejects two faces on the same three vertices (in any order).
pub fn check_duplicate_faces(faces: &[[u32; 3]]) -> Result<(), MeshError> {
    let keyed = sorted_face_keys(faces);
    for w in keyed.windows(2) {
        if w[0].0 == w[1].0 {
            let (first, second) = (w[0].1 as usize, w[1].1 as usize);
            return Err(MeshError::DuplicateFace { first, second, vertices: faces[second] });
        }
    }
    Ok(())
}

/// Counts undirected edges, rejecting non-manifold edges and inconsistent orientation.
fn edge_table(faces: &[[u32; 3]]) -> Result<usize, MeshError> {
    // (min, max, forward?, face)
    let mut half: Vec<(u32, u32, bool, u32)> = Vec::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            let (a, b) = (face[c], face[(c + 1) % 3]);
            half.push((a.min(b), a.max(b), a < b, f as u32));
        }
    }
    // Distinct keys (the face id is in them): the parallel sort gives the sequential one's order.
    half.par_sort_unstable();
    let mut edges = 0;
    let mut s = 0;
    while s < half.len() {
        let mut e = s + 1;
        while e < half.len() && half[e].0 == half[s].0 && half[e].1 == half[s].1 {
            e += 1;
        }
        let group = &half[s..e];
        if group.len() > 2 {
            return Err(MeshError::NonManifoldEdge {
                a: group[0].0,
                b: group[0].1,
                face_count: group.len(),
                faces: group.iter().map(|h| h.3 as usize).collect(),
            });
        }
        if group.len() == 2 && group[0].2 == group[1].2 {
            return Err(MeshError::InconsistentOrientation {
                a: group[0].0,
                b: group[0].1,
                first: group[0].3 as usize,
                second: group[1].3 as usize,
            });
        }
        edges += 1;
        s = e;
    }
    Ok(edges)
}

type Rings = (Vec<u32>, Vec<u32>, Vec<u32>, Vec<bool>);

/// Orders every vertex's wedges counter-clockwise into one fan.
fn ordered_rings(vertex_count: usize, faces: &[[u32; 3]]) -> Result<Rings, MeshError> {
    // Wedge at corner c of face f: the face spans from spoke f[c+1] to spoke f[c+2]
    // counter-clockwise around f[c].
    let mut wedge_offsets = vec![0u32; vertex_count + 1];
    for face in faces {
        for &v in face {
            wedge_offsets[v as usize + 1] += 1;
        }
    }
    for i in 0..vertex_count {
        wedge_offsets[i + 1] += wedge_offsets[i];
    }
    let mut fill = wedge_offsets.clone();
    let mut wedges = vec![(0u32, 0u32, 0u32); faces.len() * 3];
    for (f, face) in faces.iter().enumerate() {
        for c in 0..3 {
            let v = face[c] as usize;
            wedges[fill[v] as usize] = (face[(c + 1) % 3], face[(c + 2) % 3], f as u32);
            fill[v] += 1;
        }
    }

    let mut ring_offsets = Vec::with_capacity(vertex_count + 1);
    let mut ring_vertices = Vec::with_capacity(faces.len() * 3 + vertex_count);
    let mut ring_faces = Vec::with_capacity(faces.len() * 3 + vertex_count);
    let mut is_boundary = vec![false; vertex_count];
    ring_offsets.push(0u32);
    let mut used: Vec<bool> = Vec::new();
    for i in 0..vertex_count {
        let ws = &wedges[wedge_offsets[i] as usize..wedge_offsets[i + 1] as usize];
        if ws.is_empty() {
            ring_offsets.push(ring_vertices.len() as u32);
            continue;
        }
        // A wedge starts a fan if no wedge ends at its first spoke.
        let starts: Vec<usize> = (0..ws.len()).filter(|&a| !ws.iter().any(|w| w.1 == ws[a].0)).collect();
        if starts.len() > 1 {
            return Err(MeshError::NonManifoldVertex { vertex: i as u32, fans: starts.len() });
        }
        let boundary = starts.len() == 1;
        let start = if boundary { starts[0] } else { 0 };
        used.clear();
        used.resize(ws.len(), false);
        let mut cur = start;
        let mut visited = 0;
        loop {
            used[cur] = true;
            visited += 1;
            ring_vertices.push(ws[cur].0);
            ring_faces.push(ws[cur].2);
            let next_spoke = ws[cur].1;
            match ws.iter().position(|w| w.0 == next_spoke) {
                Some(n) if n == start => break,
                Some(n) if !used[n] => cur = n,
                Some(_) => return Err(MeshError::NonManifoldVertex { vertex: i as u32, fans: 2 }),
                None => {
                    ring_vertices.push(next_spoke);
                    ring_faces.push(NO_FACE);
                    break;
                }
            }
        }
        if visited != ws.len() {
            // Interior fans that never touch the start wedge: the vertex joins several fans.
            return Err(MeshError::NonManifoldVertex { vertex: i as u32, fans: 2 });
        }
        is_boundary[i] = boundary;
        ring_offsets.push(ring_vertices.len() as u32);
    }
    Ok((ring_offsets, ring_vertices, ring_faces, is_boundary))
}

/// Walks boundary loops: from a boundary vertex the next one is its first spoke.
fn boundary_loops(ring_offsets: &[u32], ring_vertices: &[u32], is_boundary: &[bool]) -> Vec<Vec<u32>> {
    let mut seen = vec![false; is_boundary.len()];
    let mut loops = Vec::new();
    for s in 0..is_boundary.len() {
        if !is_boundary[s] || seen[s] {
            continue;
        }
        let mut lp = Vec::new();
        let mut v = s;
        while !seen[v] {
            seen[v] = true;
            lp.push(v as u32);
            v = ring_vertices[ring_offsets[v] as usize] as usize;
        }
        loops.push(lp);
    }
    loops
}

/// Connected components of faces sharing a vertex (union-find): the
/// component of every face (length F) and the component count. Needs no
/// validation, so [`crate::mesh::cut_islands`] uses it on a cut mesh.
pub fn face_components(vertex_count: usize, faces: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for face in faces {
        let r0 = find(&mut parent, face[0]);
        for &v in &face[1..] {
            let r = find(&mut parent, v);
            if r != r0 {
                parent[r as usize] = r0;
            }
        }
    }
    let mut label = vec![u32::MAX; vertex_count];
    let mut count = 0u32;
    let comp = faces
        .iter()
        .map(|face| {
            let r = find(&mut parent, face[0]) as usize;
            if label[r] == u32::MAX {
                label[r] = count;
                count += 1;
            }
            label[r]
        })
        .collect();
    (comp, count as usize)
}
