//! Seconds of each precompute step of the solver on one generated bump, one
//! step at a time (no overlap): where the set-up time goes. Prints, asserts nothing.
//! `cargo run --release --example phases [-- FACES]`
use arappp_core::global::factor::Factorization;
use arappp_core::local::flatten::{local_flattening, RingGeometry};
use arappp_core::local::weights::Weights;
use arappp_core::mesh::generate;
use arappp_core::mesh::geometry::{angle_defects, corner_angles, corner_lengths, mollify};
use arappp_core::mesh::topology::Topology;
use faer::sparse::Triplet;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().expect("FACES")).unwrap_or(130_000);
    let g = generate::bump(n, 0.2, 0.3);
    let (pos, faces) = (&g.positions, &g.faces);
    let mut t = Instant::now();
    let mut lap = |name: &str| {
        println!("{name:<28} {:8.4} s", t.elapsed().as_secs_f64());
        t = Instant::now();
    };
    let topo = Topology::new(pos.len(), faces).unwrap();
    lap("topology");
    let mut lengths = corner_lengths(pos, faces);
    mollify(&mut lengths);
    let angles = corner_angles(&lengths);
    lap("lengths+mollify+angles");
    let geom = RingGeometry::new(&topo, faces, &lengths, &angles);
    lap("ring geometry");
    let flat = local_flattening(&topo, &geom);
    lap("flattening");
    let w = arappp_core::local::weights::ring_weights(Weights::MeanValue, &topo, &geom, &flat);
    lap("mean-value weights");
    let _sp = arappp_core::local::weights::ring_weights(Weights::ShapePreserving, &topo, &geom, &flat);
    lap("shape-preserving weights");
    let _d = angle_defects(topo.vertex_count, faces, &angles, &topo.is_boundary);
    lap("angle defects");
    let nv = topo.vertex_count;
    let mut tri = Vec::new();
    let mut sym = Vec::new();
    for i in 1..nv {
        let mut diag = 0.0;
        for s in topo.ring_offsets[i] as usize..topo.ring_offsets[i + 1] as usize {
            let j = topo.ring_vertices[s] as usize;
            diag += w[s];
            if j != 0 {
                tri.push(Triplet::new(i - 1, j - 1, -w[s]));
                sym.push(Triplet::new(i - 1, j - 1, -0.5));
            }
        }
        tri.push(Triplet::new(i - 1, i - 1, diag));
        sym.push(Triplet::new(i - 1, i - 1, 0.5 * topo.degree(i) as f64 + 1e-3));
    }
    lap("triplets");
    let _lu = Factorization::lu(nv - 1, &tri).unwrap();
    lap("LU (Eq. 6 pattern)");
    let _ch = Factorization::cholesky(nv - 1, &sym).unwrap();
    lap("Cholesky (same pattern)");
    // nested dissection on the free vertices 1..nv
    let mut side = vec![0u8; nv];
    side[0] = 3;
    let mut order = Vec::new();
    nd_order(pos, &topo.ring_offsets, &topo.ring_vertices, (1..nv as u32).collect(), &mut side, &mut order);
    let fwd: Vec<usize> = order.iter().map(|&v| v as usize - 1).collect();
    let mut inv = vec![0usize; nv - 1];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    lap("nested dissection order");
    let a = arappp_core::global::factor::sparse_matrix(nv - 1, &sym).unwrap();
    use faer::sparse::linalg::cholesky::*;
    let perm = faer::perm::PermRef::new_checked(&fwd, &inv, nv - 1);
    for (name, ord) in [("AMD", SymmetricOrdering::Amd), ("ND", SymmetricOrdering::Custom(perm))] {
        let t1 = Instant::now();
        let sym_c = factorize_symbolic_cholesky(a.symbolic(), faer::Side::Lower, ord, Default::default()).unwrap();
        let ts = t1.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let _llt = sym_c
            .factorize_numeric_llt::<f64>(
                &mut vec![0.0; sym_c.len_val()],
                a.as_ref(),
                faer::Side::Lower,
                Default::default(),
                faer::Par::Seq,
                faer::dyn_stack::MemStack::new(&mut faer::dyn_stack::MemBuffer::new(
                    sym_c.factorize_numeric_llt_scratch::<f64>(faer::Par::Seq, Default::default()),
                )),
                Default::default(),
            )
            .unwrap();
        println!("  cholesky {name}: symbolic {ts:.4} s numeric {:.4} s nnz(L) {}", t1.elapsed().as_secs_f64(), sym_c.len_val());
    }
    lap("(cholesky orderings)");
    let _l = arappp_core::methods::lscm::lscm(pos, faces, None).unwrap();
    lap("LSCM");
}

/// Nested dissection by recursive coordinate bisection: separator vertices last.
pub fn nd_order(pos: &[[f64; 3]], off: &[u32], nb: &[u32], verts: Vec<u32>, side: &mut Vec<u8>, out: &mut Vec<u32>) {
    if verts.len() <= 64 {
        out.extend(verts);
        return;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &v in &verts {
        for k in 0..3 {
            lo[k] = lo[k].min(pos[v as usize][k]);
            hi[k] = hi[k].max(pos[v as usize][k]);
        }
    }
    let ax = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap();
    let mut vs = verts;
    let mid = vs.len() / 2;
    vs.select_nth_unstable_by(mid, |&a, &b| pos[a as usize][ax].total_cmp(&pos[b as usize][ax]));
    for (k, &v) in vs.iter().enumerate() {
        side[v as usize] = if k < mid { 1 } else { 2 };
    }
    let (mut a, mut b, mut s) = (Vec::new(), Vec::new(), Vec::new());
    for &v in &vs {
        let sv = side[v as usize];
        // a vertex of side 1 with a neighbour on side 2 goes into the separator
        let cut = sv == 1 && (off[v as usize]..off[v as usize + 1]).any(|k| side[nb[k as usize] as usize] == 2);
        if cut {
            s.push(v)
        } else if sv == 1 {
            a.push(v)
        } else {
            b.push(v)
        }
    }
    for &v in &vs {
        side[v as usize] = 0;
    }
    nd_order(pos, off, nb, a, side, out);
    nd_order(pos, off, nb, b, side, out);
    out.extend(s);
}
