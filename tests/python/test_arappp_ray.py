"""docs/LIBRARIES.md's script that maps ``arappp.unwrap`` over mesh files with Ray tasks, no Blender: run as
written there, on a real local Ray, and every UV compared with an in-process ``arappp.unwrap``."""

import re
import subprocess
import sys

import numpy as np

from meshes import height_field, sphere
from blender_helpers import REPO, isolated_env

import arappp


def doc_script():
    text = (REPO / "docs" / "LIBRARIES.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    found = [b for b in blocks if "unwrap_with_ray.py" in b]
    assert len(found) == 1, "docs/LIBRARIES.md has one unwrap_with_ray.py script"
    return found[0]


def write_off(path, v, f):
    with open(path, "w") as fh:
        fh.write("OFF\n{} {} 0\n".format(len(v), len(f)))
        fh.writelines("{!r} {!r} {!r}\n".format(*map(float, p)) for p in v)
        fh.writelines("3 {} {} {}\n".format(*map(int, t)) for t in f)


def test_ray_tasks_map_arappp_over_meshes_as_the_docs_show(tmp_path):
    try:
        import ray  # noqa: F401  (requirements-dev.txt installs it: fail, do not skip, without it)
    except ImportError as ex:
        raise AssertionError("ray is not installed (pip install -r requirements-dev.txt): {}".format(ex))
    src, out = tmp_path / "meshes", tmp_path / "uv"
    (src / "sub").mkdir(parents=True)
    meshes = {"bump.off": height_field(16, 12), "sub/wave.off": height_field(10, 20, seed=3), "ball.off": sphere(2)}
    for name, (v, f) in meshes.items():
        write_off(src / name, v, f)
    v, f = height_field(6, 6)
    v = v.copy()
    v[7] = np.nan
    write_off(src / "nan.off", v, f)
    script = tmp_path / "unwrap_with_ray.py"
    script.write_text(doc_script())
    env = isolated_env(tmp_path / "env")
    proc = subprocess.run([sys.executable, str(script), str(src), str(out)], capture_output=True, text=True,
                          env=env, cwd=str(tmp_path), timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    lines = {l.split(" ", 1)[0]: l for l in proc.stdout.splitlines() if l.strip()}
    assert sorted(lines) == ["ball.off", "bump.off", "nan.off", "wave.off"], proc.stdout
    assert "non-finite coordinate" in lines["nan.off"] and not (out / "nan.npy").exists()
    for name, (v, f) in meshes.items():
        want = arappp.unwrap(*arappp.read_mesh(src / name), auto_seams=True)
        got = np.load(out / (name.split("/")[-1][:-4] + ".npy"))
        assert got.shape == (len(f), 3, 2) and got.dtype == np.float64
        assert got.tobytes() == want.uv.tobytes(), name  # the same bytes as without Ray
        assert "'flipped': 0" in lines[name.split("/")[-1]]
