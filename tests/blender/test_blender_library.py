"""blender_scripts/unwrap.py on a library (a folder tree): the manifest, resuming, persistent workers, faults
that cost only their file, on the local engine and on a real local Ray."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from blender_helpers import REPO, isolated_env

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

SCRIPT = REPO / "blender_scripts" / "unwrap.py"
ENGINES = ["local", "ray"]


def need_ray():
    """Ray is in requirements-dev.txt: a test that needs it fails, rather than skips, without it."""
    try:
        import ray  # noqa: F401
    except ImportError as ex:
        raise AssertionError("ray is not installed (pip install -r requirements-dev.txt): {}".format(ex))


def command(*args, engine="local"):
    extra = ["--engine", "ray"] if engine == "ray" else []
    return [sys.executable, str(SCRIPT), *map(str, args), *extra]


def env_for(tmp_path, extra=None):
    env = isolated_env(tmp_path / "env")
    env.update(extra or {})
    return env


def run(tmp_path, *args, engine="local", timeout=400, env=None):
    if engine == "ray":
        need_ray()
    return subprocess.run(command(*args, engine=engine), capture_output=True, text=True, cwd=str(tmp_path),
                          env=env or env_for(tmp_path), timeout=timeout)


def manifest(out):
    """Every line of OUT/manifest.jsonl, parsed (a test of a clean run: every line must parse)."""
    return [json.loads(l) for l in (Path(out) / "manifest.jsonl").read_text().splitlines() if l.strip()]


def finished_lines(out):
    """Whole lines in the manifest so far (it is being appended to)."""
    try:
        return (Path(out) / "manifest.jsonl").read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def by_path(records):
    return {r["path"]: r for r in records}


# ---- small generated meshes ----------------------------------------------------------------------

def grid(n, z=lambda x, y: 0.1 * (x * x - y * y)):
    verts = [(i / n, j / n, z(i / n, j / n)) for j in range(n + 1) for i in range(n + 1)]
    faces = []
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i
            faces.append((a, a + 1, a + n + 2, a + n + 1))
    return verts, faces


CUBE_V = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_F = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def write_obj(path, verts, faces):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        for v in verts:
            fh.write("v {} {} {}\n".format(*v))
        for f in faces:
            fh.write("f " + " ".join(str(i + 1) for i in f) + "\n")


def write_off(path, verts, faces):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        fh.write("OFF\n{} {} 0\n".format(len(verts), len(faces)))
        for v in verts:
            fh.write("{} {} {}\n".format(*v))
        for f in faces:
            fh.write("{} {}\n".format(len(f), " ".join(map(str, f))))


def good_library(root, n=4):
    """Files that all unwrap with --auto-seams: open grids (OBJ and OFF, in sub-folders) and closed cubes."""
    names = []
    for k in range(n):
        write_obj(root / "props" / "grid{}.obj".format(k), *grid(4 + k))
        names.append("props/grid{}.obj".format(k))
    write_off(root / "props" / "deep" / "bowl.off", *grid(6, lambda x, y: 0.3 * (x * x + y * y)))
    write_obj(root / "cube.obj", CUBE_V, CUBE_F)
    names += ["props/deep/bowl.off", "cube.obj"]
    return sorted(names)


def bad_files(root):
    """{relative path: what its manifest reason must say}: a corrupt file, NaN coordinates, 0 bytes."""
    (root / "bad").mkdir(parents=True, exist_ok=True)
    (root / "bad" / "corrupt.off").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
    v, f = grid(3)
    v[5] = (float("nan"), 0.5, 0.0)
    write_obj(root / "bad" / "nan.obj", v, f)
    write_off(root / "bad" / "nan.off", v, f)
    (root / "bad" / "empty.obj").write_bytes(b"")
    return {"bad/corrupt.off": "not an OFF file", "bad/nan.obj": "vertex 5 has a non-finite coordinate (nan, 0.5",
            "bad/nan.off": "non-finite coordinate", "bad/empty.obj": "empty file"}


def obj_uv_lines(path):
    return [l for l in Path(path).read_text().splitlines() if l.startswith("vt ")]


def no_partials(out):
    return [p for p in Path(out).rglob(".*.part-*")]


# ---- goals 1, 2, 5: one command, the manifest, faults cost their file --------------------------

@pytest.mark.parametrize("engine", ENGINES)
def test_library_faults_cost_only_their_file(tmp_path, engine):
    lib, out = tmp_path / "lib", tmp_path / "out"
    good = good_library(lib)
    bad = bad_files(lib)
    # An output folder that already holds other files keeps them.
    (out / "props").mkdir(parents=True)
    (out / "notes.txt").write_text("mine\n")
    (out / "props" / "texture.png").write_bytes(b"not ours")
    proc = run(tmp_path, lib, out, "--auto-seams", "--jobs", "2", engine=engine)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    recs = by_path(manifest(out))
    assert sorted(recs) == sorted(good + list(bad))
    for path in good:
        r = recs[path]
        assert r["status"] == "done" and r["reason"] is None, r
        assert r["islands"] >= 1 and r["metrics"]["flipped"] == 0 and r["metrics"]["finite"]
        assert r["sha256"].startswith("sha256:") and r["options"]["auto_seams"] is True
        assert r["worker"].startswith(engine + "-") and r["attempts"] == 1
        assert {"import", "unwrap", "write", "total"} <= set(r["seconds"])
        out_file = out / r["output"]
        assert out_file.is_file() and obj_uv_lines(out_file), out_file
    assert recs["cube.obj"]["charts"] >= 2, "Auto Seams cut the closed cube into charts"
    assert (out / "props" / "deep" / "bowl.obj").is_file(), "the output tree mirrors the input's"
    for path, why in bad.items():
        r = recs[path]
        assert r["status"] == "failed" and why in r["reason"], r
        assert "unwrap.py: {}: ".format(lib / path) in proc.stderr
    assert (out / "notes.txt").read_text() == "mine\n" and (out / "props" / "texture.png").read_bytes() == b"not ours"
    assert no_partials(out) == []
    # The summary is the last line of stderr.
    summary = [l for l in proc.stderr.splitlines() if l.startswith("unwrap.py: 10 files:")]
    assert summary and "6 done, 4 failed" in summary[-1] and "2 {} workers".format(engine) in summary[-1], \
        proc.stderr[-2000:]


def test_rerun_skips_what_is_done_and_force_redoes_it(tmp_path):
    lib, out = tmp_path / "lib", tmp_path / "out"
    good = good_library(lib, n=1)
    nbad = len(bad_files(lib))
    first = run(tmp_path, lib, out, "--auto-seams", "--json")
    assert first.returncode == 1
    lines = manifest(out)
    assert len(lines) == len(good) + nbad
    mtimes = {p: (out / by_path(lines)[p]["output"]).stat().st_mtime_ns for p in good}
    # A crash in the middle of an append leaves a cut line: reading skips it, the next record starts afresh.
    with open(out / "manifest.jsonl", "a") as fh:
        fh.write('{"path": "props/grid0.obj", "status": "do')
    second = run(tmp_path, lib, out, "--auto-seams", "--json")
    assert second.returncode == 1, "the failed files are tried again, and fail again"
    assert "skipped 1 unreadable line" in second.stderr
    recs = json.loads(second.stdout)
    skipped = [r for r in recs if r.get("skipped")]
    assert sorted(Path(r["input"]).relative_to(lib).as_posix() for r in skipped) == good
    assert {p: (out / by_path(lines)[p]["output"]).stat().st_mtime_ns for p in good} == mtimes, "not rewritten"
    text = (out / "manifest.jsonl").read_text().splitlines()
    assert len(text) == len(lines) + 1 + nbad and all(json.loads(l) for l in text[len(lines) + 1:])
    # Other options, or a changed file, are not the same work.
    write_obj(lib / "props" / "grid0.obj", *grid(7))
    third = run(tmp_path, lib, out, "--auto-seams", "--json", "--margin", "0.01")
    redone = [r for r in json.loads(third.stdout) if not r.get("skipped")]
    assert len(redone) == len(good) + nbad
    fourth = run(tmp_path, lib, out, "--auto-seams", "--json", "--margin", "0.01", "--force")
    assert not [r for r in json.loads(fourth.stdout) if r.get("skipped")]


def test_engine_ray_without_ray_is_one_clear_line_and_local_needs_no_ray(tmp_path):
    hide = tmp_path / "noray"
    hide.mkdir()
    (hide / "ray.py").write_text("raise ImportError('No module named ray (hidden by the test)', name='ray')\n")
    env = env_for(tmp_path)
    env["PYTHONPATH"] = os.pathsep.join([str(hide), env["PYTHONPATH"]])
    lib, out = tmp_path / "lib", tmp_path / "out"
    good_library(lib, n=1)
    proc = subprocess.run(command(lib, out, "--auto-seams") + ["--engine", "ray"], capture_output=True, text=True,
                          env=env, timeout=300)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert "--engine ray needs Ray" in proc.stderr and "pip install ray" in proc.stderr
    assert not (out / "manifest.jsonl").exists() or manifest(out) == []
    proc = subprocess.run(command(lib, out, "--auto-seams"), capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert len(manifest(out)) == 3


# ---- goal 4: the same UVs from both engines --------------------------------------------------------

def test_ray_engine_writes_the_local_engines_bytes(tmp_path):
    lib = tmp_path / "lib"
    good = good_library(lib, n=1)
    a = run(tmp_path, lib, tmp_path / "local", "--auto-seams", "--jobs", "2")
    b = run(tmp_path, lib, tmp_path / "ray", "--auto-seams", "--jobs", "2", engine="ray")
    assert a.returncode == 0 and b.returncode == 0, a.stderr[-2000:] + b.stderr[-2000:]
    ra, rb = by_path(manifest(tmp_path / "local")), by_path(manifest(tmp_path / "ray"))
    assert sorted(ra) == sorted(rb) == good
    for p in good:
        fa, fb = tmp_path / "local" / ra[p]["output"], tmp_path / "ray" / rb[p]["output"]
        assert obj_uv_lines(fa), p
        assert fa.read_bytes() == fb.read_bytes(), p
    # And one Blender per file writes the same bytes as a worker that ran others before.
    c = run(tmp_path, lib, tmp_path / "fresh", "--auto-seams", "--jobs", "1", "--max-files-per-worker", "1")
    assert c.returncode == 0
    for p in good:
        assert (tmp_path / "fresh" / ra[p]["output"]).read_bytes() == (tmp_path / "local" / ra[p]["output"]).read_bytes()


# ---- goal 5: a killed worker, a stopped run ---------------------------------------------------------

def wait_for(predicate, timeout, what):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = predicate()
        if got:
            return got
        time.sleep(0.02)
    raise AssertionError("timed out waiting for " + what)


def status_of(status_dir, name):
    """(pid, worker id) of the worker whose status file says it is on the file ``name`` now."""
    for p in Path(status_dir).glob("*.json"):
        try:
            s = json.loads(p.read_text())
        except ValueError:
            continue
        if s.get("file") and Path(s["file"]).name == name:
            return s["pid"], s["id"]
    return None


@pytest.mark.parametrize("engine", ENGINES)
def test_worker_killed_in_the_middle_of_a_file_is_replaced_and_the_file_retried(tmp_path, engine):
    lib, out, status = tmp_path / "lib", tmp_path / "out", tmp_path / "status"
    good = good_library(lib, n=1)
    # Large enough that the kill lands while it is being unwrapped (seconds, against milliseconds for the rest).
    write_obj(lib / "big.obj", *grid(120))
    if engine == "ray":
        need_ray()
    proc = subprocess.Popen(command(lib, out, "--auto-seams", "--jobs", "2", "--status-dir", status, "--no-progress",
                                    engine=engine),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env_for(tmp_path))
    try:
        pid, killed = wait_for(lambda: status_of(status, "big.obj"), 240, "a worker to start big.obj")
        time.sleep(0.3)  # into the unwrap, past the import
        os.kill(pid, signal.SIGKILL)
        _stdout, stderr = proc.communicate(timeout=400)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr[-3000:]
    recs = by_path(manifest(out))
    assert sorted(recs) == sorted(good + ["big.obj"])
    big = recs["big.obj"]
    assert big["status"] == "done" and big["attempts"] == 2, big
    assert big["worker"] != killed, "retried on another worker"
    assert all(recs[p]["status"] == "done" for p in good)
    assert obj_uv_lines(out / "big.obj") and (out / "big.obj").read_text().rstrip().endswith(
        tuple("0123456789")), "a whole OBJ"
    assert no_partials(out) == []


@pytest.mark.parametrize("engine", ENGINES)
def test_sigterm_stops_cleanly_and_the_next_run_resumes(tmp_path, engine):
    lib, out = tmp_path / "lib", tmp_path / "out"
    names = []
    for k in range(6):
        write_obj(lib / "g{:02d}.obj".format(k), *grid(8 + k))
        names.append("g{:02d}.obj".format(k))
    if engine == "ray":
        need_ray()
    proc = subprocess.Popen(command(lib, out, "--jobs", "1", "--no-progress", engine=engine),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env_for(tmp_path))
    try:
        wait_for(lambda: finished_lines(out) >= 2, 240, "two finished files")
        proc.send_signal(signal.SIGTERM)
        _stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, stderr[-3000:]
    assert "stopped by signal 15" in stderr and "Traceback" not in stderr, stderr[-3000:]
    first = manifest(out)  # every line parses: nothing half-written
    assert 2 <= len(first) < len(names)
    assert all(r["status"] == "done" and (out / r["output"]).is_file() for r in first)
    assert no_partials(out) == []
    again = run(tmp_path, lib, out, "--jobs", "2", "--json", engine=engine)
    assert again.returncode == 0, again.stderr[-3000:]
    recs = json.loads(again.stdout)
    assert sum(1 for r in recs if r.get("skipped")) == len(first)
    assert sorted(by_path(manifest(out))) == names


def test_a_file_over_the_timeout_stops_its_worker_and_fails_alone(tmp_path):
    lib, out = tmp_path / "lib", tmp_path / "out"
    write_obj(lib / "big.obj", *grid(150))
    write_obj(lib / "small.obj", *grid(4))
    proc = run(tmp_path, lib, out, "--jobs", "1", "--timeout", "0.5")
    assert proc.returncode == 1, proc.stderr[-3000:]
    recs = by_path(manifest(out))
    assert recs["small.obj"]["status"] == "done"
    assert recs["big.obj"]["status"] == "failed" and recs["big.obj"]["attempts"] == 1
    assert recs["big.obj"]["reason"].startswith("timed out after 0.5 s"), recs["big.obj"]
    assert not (out / "big.obj").exists() and no_partials(out) == []
