//! Sets `cfg(shared_meshes)` when ../shared/meshes is beside the checkout, so the tests that read it are
//! compiled as `#[ignore]`d, with the reason, when it is not: `cargo test` then reports them as ignored
//! instead of passing them silently.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(shared_meshes)");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes");
    println!("cargo::rerun-if-changed={}", dir.display());
    if dir.is_dir() {
        println!("cargo::rustc-cfg=shared_meshes");
    }
}
