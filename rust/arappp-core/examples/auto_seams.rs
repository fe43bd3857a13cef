//! Auto Seams on meshes from the command line: charts, seam length and the
//! §3.2 metrics per mesh, with the product's options.
//! `cargo run --release -p arappp-core --example auto_seams -- MESH... [--l2 1.1] [--area 0.05] [--merge 16] [--phases]`
use arappp_core::{io, unwrap_charts, ChartBound, GlobalSystem, InitialMap, Options};
use std::path::Path;
use std::time::Instant;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut bound = ChartBound::default();
    if let Some(i) = args.iter().position(|a| a == "--l2") {
        let value = args.get(i + 1).and_then(|v| v.parse().ok()).unwrap_or_else(|| {
            eprintln!("--l2 takes a number");
            std::process::exit(2)
        });
        bound = bound.with_l2_stretch(value);
        args.drain(i..i + 2);
    }
    if let Some(i) = args.iter().position(|a| a == "--merge") {
        let value = args.get(i + 1).and_then(|v| v.parse().ok()).unwrap_or_else(|| {
            eprintln!("--merge takes a number of rounds");
            std::process::exit(2)
        });
        bound = bound.with_merge_rounds(value);
        args.drain(i..i + 2);
    }
    if let Some(i) = args.iter().position(|a| a == "--area") {
        bound = bound.with_area(args.get(i + 1).and_then(|v| v.parse().ok()));
        args.drain(i..i + 2);
    }
    let phases = args.iter().any(|a| a == "--phases");
    args.retain(|a| a != "--phases");
    if args.is_empty() {
        eprintln!("usage: auto_seams MESH... [--l2 BOUND]");
        std::process::exit(2);
    }
    let options = Options::default().with_global_system(GlobalSystem::Auto).with_initial_map(InitialMap::Auto).with_no_flip(true);
    println!("| mesh | faces | charts | failed | seam length / sqrt(area) | area | angle | L2 | max chart L2 | flipped | s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for path in &args {
        let mesh = match io::read_mesh(Path::new(path)) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("{path}: {e}");
                std::process::exit(1);
            }
        };
        let t = Instant::now();
        let charts = match unwrap_charts(&mesh.positions, &mesh.faces, &[], &[], &options, &bound, None) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{path}: {e}");
                continue;
            }
        };
        let secs = t.elapsed().as_secs_f64();
        if phases {
            // Summed over every trial solve of every chart (islands run in parallel, so above wall time).
            eprintln!("{path}: {:?}", charts.unwrap.timings);
        }
        let area3: f64 = mesh
            .faces
            .iter()
            .map(|f| {
                arappp_core::geometry::area_3d(mesh.positions[f[0] as usize], mesh.positions[f[1] as usize], mesh.positions[f[2] as usize])
            })
            .sum();
        let Some(m) = charts.unwrap.metrics else {
            eprintln!("{path}: no chart could be unwrapped");
            continue;
        };
        let max_l2 = charts.unwrap.islands.iter().filter_map(|r| r.metrics.map(|m| m.l2_stretch)).fold(0.0, f64::max);
        println!(
            "| {} | {} | {} | {} | {:.2} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.2} |",
            Path::new(path).file_name().unwrap().to_string_lossy(),
            mesh.faces.len(),
            charts.unwrap.islands.len(),
            charts.failed,
            charts.seam_length / area3.sqrt(),
            m.area,
            m.angle,
            m.l2_stretch,
            max_l2,
            m.flipped,
            secs
        );
    }
}
