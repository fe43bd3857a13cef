//! The examples as a user runs them from the README: exit status and what
//! they print, for the cases where they used to mislead (a hint naming an
//! option the example did not have, a path printed twice, a panic with a
//! backtrace for a missing file).
//!
//! Each test runs `cargo run --example` (same profile as this test), so the
//! example is built if needed; the library is already built for this test.

use std::path::PathBuf;
use std::process::{Command, Output};

fn run_example(name: &str, args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["run", "--quiet", "-p", "arappp-core", "--example", name]);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    cmd.arg("--").args(args);
    // A backtrace would hide whether the example panicked: ask for none, then look for the panic itself.
    cmd.env_remove("RUST_BACKTRACE");
    cmd.output().expect("cargo runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("arappp-examples-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A closed octahedron as OFF, faces counter-clockwise from outside.
fn octahedron_off(dir: &std::path::Path) -> PathBuf {
    let path = dir.join("octahedron.off");
    let text = "OFF\n6 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n\
                3 0 2 4\n3 2 1 4\n3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";
    std::fs::write(&path, text).unwrap();
    path
}

/// A user error: non-zero exit, one line on stderr, no panic.
fn assert_one_line_error(out: &Output) -> String {
    let err = text(&out.stderr);
    assert!(!out.status.success(), "expected a failure, got success; stderr: {err}");
    assert!(!err.contains("panicked"), "the example panicked: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "expected a one-line error, got: {err}");
    err
}

#[test]
fn unwrap_example_hint_names_its_own_auto_cut_flag_and_the_flag_works() {
    let dir = scratch("autocut");
    let input = octahedron_off(&dir);
    let output = dir.join("out.obj");
    let (input, output) = (input.to_str().unwrap(), output.to_str().unwrap());

    let refused = run_example("unwrap", &[input, output]);
    let err = text(&refused.stderr);
    assert!(!refused.status.success());
    assert!(err.contains("--auto-cut"), "the hint must name the example's flag: {err}");

    let cut = run_example("unwrap", &[input, output, "--auto-cut"]);
    let stdout = text(&cut.stdout);
    assert!(cut.status.success(), "--auto-cut failed: {}{stdout}", text(&cut.stderr));
    let written = std::fs::read_to_string(output).unwrap();
    assert_eq!(written.lines().filter(|l| l.starts_with("f ")).count(), 8);
    // The time line must not present the wall time as the sum of the phases.
    let time = stdout.lines().find(|l| l.starts_with("time:")).expect("a time line");
    assert!(time.contains("overlap") && time.contains("wall"), "{time}");
}

#[test]
fn unknown_mesh_format_names_the_path_once() {
    let dir = scratch("format");
    let input = dir.join("mesh.ply");
    std::fs::write(&input, "ply\n").unwrap();
    let out = run_example("unwrap", &[input.to_str().unwrap(), dir.join("o.obj").to_str().unwrap()]);
    let err = assert_one_line_error(&out);
    assert_eq!(err.matches("mesh.ply").count(), 1, "{err}");
    assert!(err.contains("unknown mesh format"), "{err}");
}

#[test]
fn bench_with_a_missing_mesh_is_a_one_line_error() {
    let missing = scratch("bench").join("no_such_face.obj");
    let out = run_example("bench", &["--sizes", "1000", "--mesh", missing.to_str().unwrap()]);
    let err = assert_one_line_error(&out);
    assert!(err.contains("no_such_face.obj"), "{err}");
}

#[test]
fn table2_without_the_shared_meshes_is_a_one_line_error() {
    let empty = scratch("table2");
    let out = run_example("table2", &[empty.to_str().unwrap()]);
    let err = assert_one_line_error(&out);
    assert!(err.contains("shared meshes"), "{err}");
}
