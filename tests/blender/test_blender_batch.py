"""blender_scripts/unwrap.py end to end, each run in its own process as a user would run it."""

import json
import math
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from blender_helpers import REPO, SHARED_MESHES, isolated_env, read_off, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")
pytest.importorskip("arappp", reason="the arappp binding is not installed (make develop)")

SCRIPT = REPO / "blender_scripts" / "unwrap.py"


def batch(tmp_path, *args, check=True):
    proc = subprocess.run([sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True,
                          env=isolated_env(tmp_path / "env"), cwd=str(tmp_path), timeout=300)
    if check:
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def json_records(proc):
    # Strict: with --json, stdout is the one JSON document and nothing else.
    return json.loads(proc.stdout)


def obj_uvs(path):
    vt = [tuple(float(x) for x in l.split()[1:3]) for l in path.read_text().splitlines() if l.startswith("vt ")]
    faces = [l for l in path.read_text().splitlines() if l.startswith("f ")]
    return vt, faces


def write_obj(path, verts, faces):
    with open(path, "w") as fh:
        for v in verts:
            fh.write("v {:.17g} {:.17g} {:.17g}\n".format(*v))
        for f in faces:
            fh.write("f " + " ".join(str(i + 1) for i in f) + "\n")


def test_suzanne_to_obj_with_layout_and_metrics(tmp_path):
    out = tmp_path / "out" / "suzanne.obj"
    proc = batch(tmp_path, "@suzanne", out, "--json", "--layout", tmp_path / "out" / "layout.png",
                 "--metrics", tmp_path / "out" / "metrics.json")
    rec = json_records(proc)[0]
    assert rec["finite"] and rec["flipped"] == 0
    assert rec["islands"] > 1 and rec["failed_islands"] == []
    assert rec["seams_marked"] > 0 and rec["faces"] == 500
    for key in ("angle", "area", "l2_stretch"):
        assert math.isfinite(rec[key])
    vt, faces = obj_uvs(out)
    assert len(faces) == 500 and all("/" in f for f in faces)
    assert vt and all(-1e-6 <= c <= 1 + 1e-6 for uv in vt for c in uv)
    assert (tmp_path / "out" / "layout.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["faces"] == 500


def test_table_output_and_blender_style_argv(tmp_path):
    # "blender --background --python unwrap.py -- IN OUT": the arguments after "--" are ours.
    proc = batch(tmp_path, "--", "@suzanne", tmp_path / "s.ply")
    lines = proc.stdout.splitlines()
    header = [i for i, l in enumerate(lines) if l.startswith("input ")]
    assert header, proc.stdout[-2000:]
    row = lines[header[0] + 1].split()
    assert row[0] == "@suzanne" and row[1] == "500" and row[3] == "0"
    assert (tmp_path / "s.ply").stat().st_size > 0


def test_blend_with_marked_seams_to_glb(tmp_path):
    blend = tmp_path / "seamed.blend"
    run_in_blender("""
import bpy
from blender_helpers import *
ob = suzanne_with_seams()
for o in list(bpy.data.objects):
    if o is not ob:
        bpy.data.objects.remove(o)
bpy.ops.wm.save_as_mainfile(filepath={!r})
emit(dict(seams=sum(e.use_seam for e in ob.data.edges)))
""".format(str(blend)), tmp_path / "mk")
    out = tmp_path / "seamed.glb"
    rec = json_records(batch(tmp_path, blend, out, "--json"))[0]
    assert rec["seams_marked"] > 0 and rec["islands"] > 1
    assert rec["finite"] and rec["flipped"] == 0
    data = out.read_bytes()
    assert data[:4] == b"glTF"
    (chunk_len,) = struct.unpack("<I", data[12:16])
    gltf = json.loads(data[20:20 + chunk_len])
    attrs = gltf["meshes"][0]["primitives"][0]["attributes"]
    assert "TEXCOORD_0" in attrs


def test_obj_with_seam_file_maps_vertices(tmp_path):
    off = SHARED_MESHES / "blob-closed.off"
    sel = SHARED_MESHES / "blob.selection.txt"
    if not (off.exists() and sel.exists()):
        pytest.skip("shared meshes blob-closed.off / blob.selection.txt not found in {}".format(SHARED_MESHES))
    verts, faces = read_off(off)
    obj = tmp_path / "blob-closed.obj"
    write_obj(obj, verts, faces)
    rec = json_records(batch(tmp_path, obj, tmp_path / "blob_uv.obj", "--seams", sel, "--json"))[0]
    # The closed blob only unwraps if all 6 seam edges landed on the right Blender edges.
    assert rec["seam_edges"] == 6 and rec["seam_edges_missing"] == 0
    assert rec["failed_islands"] == [] and rec["islands"] == 1
    assert rec["finite"] and rec["flipped"] == 0


def test_closed_mesh_without_seams_reports_island(tmp_path):
    off = SHARED_MESHES / "blob-closed.off"
    if not off.exists():
        pytest.skip("shared mesh {} not found".format(off))
    proc = batch(tmp_path, off, tmp_path / "b.obj", "--json", check=False)
    assert proc.returncode == 1, "nothing was unwrapped: that is a failure"
    rec = json_records(proc)[0]
    assert rec["islands"] == 0
    assert rec["failed_islands"][0]["faces"] == 276
    assert "disk" in rec["failed_islands"][0]["error"]


def test_folder_with_worker_pool(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    names = ["nefertiti.off", "pig.off"]
    for n in names:
        if not (SHARED_MESHES / n).exists():
            pytest.skip("shared mesh {} not found".format(SHARED_MESHES / n))
        (src / n).symlink_to(SHARED_MESHES / n)
    out = tmp_path / "out"
    recs = json_records(batch(tmp_path, src, out, "--json", "--jobs", "2"))
    assert sorted(r["input"].split("/")[-1] for r in recs) == names
    for r in recs:
        assert "error" not in r, r
        assert r["finite"] and r["failed_islands"] == []
    # The outputs, and the library run's manifest (tests/test_blender_library.py).
    assert sorted(p.name for p in out.iterdir()) == ["manifest.jsonl", "nefertiti.obj", "pig.obj"]


# ---- exit status, stdout and errors --------------------------------------------------------------

CUBE_V = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_F = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
# An open strip of two quads beside the cube: an island that always unwraps.
STRIP_V = [(3, 0, 0), (4, 0, 0), (4, 1, 0), (3, 1, 0), (5, 0, 0), (5, 1, 0)]
STRIP_F = [(8, 9, 10, 11), (9, 12, 13, 10)]


def write_obj_uv(path, verts, faces, uvs):
    """An OBJ with one UV per face corner (``uvs[f][k]``), so each face's old UVs are recognisable."""
    with open(path, "w") as fh:
        for v in verts:
            fh.write("v {} {} {}\n".format(*v))
        k = 0
        lines = []
        for f, fuv in zip(faces, uvs):
            ids = []
            for vi, uv in zip(f, fuv):
                fh.write("vt {:.6f} {:.6f}\n".format(*uv))
                k += 1
                ids.append("{}/{}".format(vi + 1, k))
            lines.append("f " + " ".join(ids) + "\n")
        fh.writelines(lines)


def obj_face_uvs(path):
    """[[(u, v) per corner] per face] of an OBJ, faces in file order."""
    vt, out = [], []
    for line in Path(path).read_text().splitlines():
        t = line.split()
        if t and t[0] == "vt":
            vt.append((round(float(t[1]), 5), round(float(t[2]), 5)))
        elif t and t[0] == "f":
            out.append([vt[int(c.split("/")[1]) - 1] if len(c.split("/")) > 1 and c.split("/")[1] else None
                        for c in t[1:]])
    return out


def last_line(text):
    lines = [l for l in text.splitlines() if l.strip()]
    return lines[-1] if lines else ""


def test_closed_cube_without_auto_cut_fails_and_writes_no_made_up_uvs(tmp_path):
    obj = tmp_path / "cube.obj"
    write_obj(obj, CUBE_V, CUBE_F)
    out = tmp_path / "cube_uv.obj"
    proc = batch(tmp_path, obj, out, "--layout", tmp_path / "layout.png", check=False)
    assert proc.returncode == 1, proc.stdout + proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and not (tmp_path / "layout.png").exists()
    assert "layout not written: no UVs to draw" in proc.stdout
    line = last_line(proc.stderr)
    assert line.startswith("unwrap.py: {}: nothing unwrapped".format(obj)) and "not a disk" in line, line
    assert "--auto-cut" in line
    # The cube had no UV map: OUT has none either, rather than every corner at (0, 0).
    text = out.read_text()
    assert not [l for l in text.splitlines() if l.startswith("vt ")], text[:500]
    assert "did not unwrap 6 faces (no UV map written)" in proc.stdout
    # Accepting partial results does not accept an empty one.
    assert batch(tmp_path, obj, out, "--allow-partial", check=False).returncode == 1
    rec = json_records(batch(tmp_path, obj, out, "--auto-cut", "--json"))[0]
    assert rec["failure"] is None and rec["failed_islands"] == [] and rec["flipped"] == 0


def test_failed_island_keeps_old_uvs_and_fails_unless_partial_allowed(tmp_path):
    verts, faces = CUBE_V + STRIP_V, CUBE_F + STRIP_F
    old = [[(0.1 * (i + 1) + 0.01 * k, 0.5 + 0.02 * k) for k in range(4)] for i in range(len(faces))]
    obj = tmp_path / "cube_and_strip.obj"
    write_obj_uv(obj, verts, faces, old)
    out = tmp_path / "out.obj"
    proc = batch(tmp_path, obj, out, "--json", check=False)
    assert proc.returncode == 1
    rec = json_records(proc)[0]
    assert rec["islands"] == 1 and [f["faces"] for f in rec["failed_islands"]] == [6]
    assert rec["failed_islands"][0]["old_uvs_kept"] is True and rec["written"] is True
    assert "--allow-partial" in rec["failure"] and rec["failure"] in proc.stderr
    got = obj_face_uvs(out)
    assert got[:6] == [[(round(u, 5), round(v, 5)) for u, v in f] for f in old[:6]], "the cube's old UVs"
    assert got[6:] != [[(round(u, 5), round(v, 5)) for u, v in f] for f in old[6:]], "the strip was unwrapped"
    # Metrics describe the unwrapped strip only (a flat strip: no distortion), not the cube's old UVs.
    assert rec["unwrapped_faces"] == 2 and rec["angle"] < 1e-6 and rec["area"] < 1e-6
    proc = batch(tmp_path, obj, out, "--allow-partial", "--json")
    assert json_records(proc)[0]["failure"] is None


def test_partial_result_on_a_mesh_without_uvs_is_written_only_when_allowed(tmp_path):
    obj = tmp_path / "cube_and_strip.obj"
    write_obj(obj, CUBE_V + STRIP_V, CUBE_F + STRIP_F)
    out = tmp_path / "out.obj"
    proc = batch(tmp_path, obj, out, "--json", check=False)
    assert proc.returncode == 1
    rec = json_records(proc)[0]
    assert rec["written"] is False and not out.exists()
    assert "not unwrapped and without old UVs" in rec["failure"] and "(0, 0)" in rec["failure"]
    proc = batch(tmp_path, obj, out, "--allow-partial")
    assert "did not unwrap 6 faces (no old UVs; written at (0, 0))" in proc.stdout
    assert len(obj_face_uvs(out)) == 8


def test_json_stdout_is_exactly_one_document(tmp_path):
    obj = tmp_path / "strip.obj"
    write_obj(obj, [(v[0] - 3, v[1], v[2]) for v in STRIP_V], [tuple(i - 8 for i in f) for f in STRIP_F])
    proc = batch(tmp_path, obj, tmp_path / "strip.glb", "--json")
    recs = json.loads(proc.stdout)
    assert len(recs) == 1 and recs[0]["failure"] is None and recs[0]["islands"] == 1
    # Blender's own lines were moved to stderr, not lost.
    assert "OBJ import of" in proc.stderr


def _png_bytes():
    return b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4


@pytest.mark.parametrize("name,content,reason", [
    ("missing.obj", None, "no such file"),
    ("picture.off", _png_bytes(), "not an OFF file"),
    ("truncated.off", b"OFF\n100 10 0\n0 0 0\n", "malformed OFF file"),
    ("empty.obj", b"", "empty file"),
    ("noise.glb", bytes(range(256)) * 8, "Bad glTF"),
    ("noise.ply", bytes(range(256)) * 8, "PLY"),
    ("noise.blend", bytes(range(256)) * 8, "not supported"),
    ("text.obj", b"hello\nworld\n", "no mesh with faces"),
    ("mesh.xyz", b"1 2 3\n", "unsupported input format"),
], ids=lambda x: x if isinstance(x, str) and "." in x else None)
def test_bad_input_is_one_line_naming_the_file(tmp_path, name, content, reason):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    for extra in ((), ("--json",)):
        proc = batch(tmp_path, path, tmp_path / "out.obj", *extra, check=False)
        assert proc.returncode == 1, proc.stderr[-2000:]
        assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
        line = last_line(proc.stderr)
        assert line.startswith("unwrap.py: {}: ".format(path)) and reason in line, line
        if extra:
            rec = json.loads(proc.stdout)[0]
            assert reason in rec["error"] and rec["failure"] == rec["error"]
        else:
            assert proc.stdout == ""
    assert not (tmp_path / "out.obj").exists()


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads any file")
def test_unreadable_input_is_one_line(tmp_path):
    path = tmp_path / "locked.obj"
    write_obj(path, CUBE_V, CUBE_F)
    path.chmod(0)
    proc = batch(tmp_path, path, tmp_path / "out.obj", check=False)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    line = last_line(proc.stderr)
    assert line.startswith("unwrap.py: {}: cannot read it".format(path)), line


def test_folder_mode_fails_on_a_failed_file_and_reports_readable_errors(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    write_obj(src / "cube.obj", CUBE_V, CUBE_F)
    write_obj(src / "strip.obj", [(v[0] - 3, v[1], v[2]) for v in STRIP_V], [tuple(i - 8 for i in f) for f in STRIP_F])
    proc = batch(tmp_path, src, tmp_path / "out", "--json", check=False)
    assert proc.returncode == 1, "every island of cube.obj failed"
    recs = {Path(r["input"]).name: r for r in json.loads(proc.stdout)}
    assert recs["strip.obj"]["failure"] is None
    assert recs["cube.obj"]["failure"].startswith("nothing unwrapped") and "not a disk" in recs["cube.obj"]["failure"]
    assert "unwrap.py: {}: nothing unwrapped".format(src / "cube.obj") in proc.stderr
    (src / "picture.off").write_bytes(_png_bytes())
    proc = batch(tmp_path, src, tmp_path / "out", check=False)
    assert proc.returncode == 1
    row = [l for l in proc.stdout.splitlines() if l.startswith("picture.off")]
    assert len(row) == 1 and row[0].split("error: ", 1)[1].strip() == "not an OFF file (no OFF header)", proc.stdout
    assert "{" not in proc.stdout and "Traceback" not in proc.stderr


# ---- seams from the UV map -------------------------------------------------------------------

def test_seams_from_uv_recovers_the_islands_of_a_generated_cube(tmp_path):
    obj = tmp_path / "uvcube.obj"
    made, _ = run_in_blender("""
import bpy
from blender_helpers import *
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
ob, seams = cube_with_uv_islands()
bpy.ops.wm.obj_export(filepath={!r}, export_uv=True, export_materials=False, forward_axis='Y', up_axis='Z')
emit(dict(seams=seams, islands=uv_island_count(ob), left=sum(e.use_seam for e in ob.data.edges)))
""".format(str(obj)), tmp_path / "mk")
    assert made == dict(seams=36, islands=6, left=0)
    proc = batch(tmp_path, obj, tmp_path / "plain.obj", "--json", check=False)
    assert proc.returncode == 1 and "not a disk" in json_records(proc)[0]["failure"]
    rec = json_records(batch(tmp_path, obj, tmp_path / "seamed.obj", "--seams-from-uv", "--json"))[0]
    assert rec["seams_from_uv"] is True and rec["seams_marked"] == 36
    assert rec["islands"] == 6 and rec["failed_islands"] == [] and rec["flipped"] == 0 and rec["finite"]


def test_seams_from_uv_without_a_uv_map_is_an_error(tmp_path):
    obj = tmp_path / "cube.obj"
    write_obj(obj, CUBE_V, CUBE_F)
    proc = batch(tmp_path, obj, tmp_path / "out.obj", "--seams-from-uv", check=False)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    line = last_line(proc.stderr)
    assert line.startswith("unwrap.py: {}: ".format(obj)) and "no UV map to take seams from" in line, line


def test_seams_from_uv_on_spot_keeps_its_13_islands(tmp_path, shared_meshes):
    spot = shared_meshes / "real" / "spot.obj"
    if not spot.is_file():
        pytest.skip("shared mesh {} not found".format(spot))
    rec = json_records(batch(tmp_path, spot, tmp_path / "spot_uv.obj", "--seams-from-uv", "--json"))[0]
    assert rec["seams_marked"] == 288
    assert rec["islands"] == 13 and rec["failed_islands"] == []
    assert rec["flipped"] == 0 and rec["finite"]
