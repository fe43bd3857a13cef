//! One default-product run (Auto system and start, 5 iterations) on a generated bump, for profilers.
//! `cargo run --release --example one_run -- FACES`
use arappp_core::{generate, GlobalSystem, InitialMap, Options, Solver};
fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().expect("FACES")).unwrap_or(130_000);
    let g = generate::bump(n, 0.2, 0.3);
    let opts = Options::default().with_global_system(GlobalSystem::Auto).with_initial_map(InitialMap::Auto).with_max_iterations(5).with_tolerance(0.0).with_max_restarts(0);
    let t = std::time::Instant::now();
    let r = Solver::new(&g.positions, &g.faces, &opts).unwrap().solve().unwrap();
    println!("{:.3} s {:?}", t.elapsed().as_secs_f64(), r.timings);
}
