//! What the integration tests share: the meshes of ../shared/meshes beside the checkout.
//!
//! A test that reads them carries
//! `#[cfg_attr(not(shared_meshes), ignore = "needs ../shared/meshes beside the checkout")]`: `build.rs` sets
//! `shared_meshes` when the folder is there, so without it `cargo test` lists the test as ignored, with that
//! reason, instead of passing it without testing. With the folder there, a missing file is a failure.

#![allow(dead_code)] // each test crate uses its own part of this module

use arappp_core::mesh::io::{read_mesh, MeshData};
use std::path::PathBuf;

/// `../shared/meshes/<name>`, which must exist.
pub fn shared_path(name: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/meshes").join(name);
    assert!(path.exists(), "{} not found, yet ../shared/meshes is there", path.display());
    path
}

/// The shared mesh `name` (OFF or OBJ), read by the core's reader.
pub fn shared_mesh(name: &str) -> MeshData {
    let path = shared_path(name);
    read_mesh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
