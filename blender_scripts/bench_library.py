# SPDX-License-Identifier: GPL-3.0-or-later
"""Files per minute of a library run (``unwrap.py LIBRARY/ OUT/ --auto-seams``) with persistent workers
against one Blender process per file, and on Ray: ``bench.py --tables library`` (``--library-quick``:
7 small generated files, three of the runs, in well under a minute, for CI).

The library: every shared mesh (../shared/meshes, with real/), when present, and generated ones (height
fields of several sizes, and closed spheres and cubes), at least 40 files. Each run is the whole command
in a fresh process, timed from its start to its exit (worker start-up included), into its own OUT with
``--force``; each run's outputs are compared byte for byte with the one-process-per-file run's.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

SHARED_MESHES = HERE.parent.parent / "shared" / "meshes"

# (label, engine, workers, extra flags, in the quick form too); the first is the baseline of the ratios.
RUNS = (
    ("one process per file", "local", 1, ["--max-files-per-worker", "1"], True),
    ("one process per file", "local", 2, ["--max-files-per-worker", "1"], False),
    ("persistent workers", "local", 1, [], True),
    ("persistent workers", "local", 2, [], True),
    ("Ray actors (local Ray)", "ray", 2, [], False),
)


def write_obj(path, V, F):
    with open(path, "w") as fh:
        fh.writelines("v {!r} {!r} {!r}\n".format(*map(float, v)) for v in V)
        fh.writelines("f {} {} {}\n".format(*(int(i) + 1 for i in f)) for f in F)


def make_library(root, quick):
    """Fills ``root`` (links to the shared meshes, generated OBJ files); returns the file count."""
    import conftest as ct
    root.mkdir(parents=True, exist_ok=True)
    n = 0
    if not quick and SHARED_MESHES.is_dir():
        for sub in ("", "real"):
            (root / (sub or "shared")).mkdir(exist_ok=True)
            for p in sorted((SHARED_MESHES / sub).glob("*")):
                if p.suffix in (".off", ".obj"):
                    (root / (sub or "shared") / p.name).symlink_to(p)
                    n += 1
    gen = root / "generated"
    gen.mkdir(exist_ok=True)
    sizes = (6, 8, 10) if quick else (8, 12, 16, 20, 24, 32, 40, 48, 56, 64, 80, 96)
    for k, s in enumerate(sizes):
        write_obj(gen / "bump{:02d}.obj".format(k), *ct.height_field(s, s, seed=k))
        n += 1
    for k, sub in enumerate((1, 2) if quick else (1, 2, 3, 2, 3, 4)):
        write_obj(gen / "sphere{:02d}.obj".format(k), *ct.sphere(sub))
        n += 1
    cube_v = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
    cube_f = [(0, 3, 2), (0, 2, 1), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7),
              (2, 7, 6), (3, 0, 4), (3, 4, 7)]
    for k in range(2 if quick else 4):
        s = 1.0 + k
        write_obj(gen / "cube{:02d}.obj".format(k), [(x * s, y, z) for x, y, z in cube_v], cube_f)
        n += 1
    return n


def run_library(lib, out, engine, workers, extra):
    cmd = [sys.executable, str(HERE / "unwrap.py"), str(lib), str(out), "--auto-seams", "--force", "--no-progress",
           "--jobs", str(workers), "--engine", engine] + extra
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    recs = [json.loads(l) for l in (out / "manifest.jsonl").read_text().splitlines() if l.strip()] \
        if (out / "manifest.jsonl").exists() else []
    last = {r["path"]: r for r in recs}
    return dict(seconds=seconds, returncode=proc.returncode, files=len(last),
                done=sum(r["status"] == "done" for r in last.values()),
                failed=sorted(p for p, r in last.items() if r["status"] != "done"),
                outputs={p: r["output"] for p, r in last.items() if r["status"] == "done"},
                stderr_tail=proc.stderr[-1500:])


def run(out_dir, quick=False):
    """Every run of RUNS on one library; returns the rows for ``report_lines``."""
    import shutil
    out_dir = Path(out_dir)
    load = os.getloadavg()[0]
    lib = out_dir / "library"
    shutil.rmtree(lib, ignore_errors=True)
    files = make_library(lib, quick)
    try:
        import ray  # noqa: F401
        have_ray = True
    except ImportError:
        have_ray = False
    rows = []
    base = None
    for label, engine, workers, extra, in_quick in RUNS:
        if quick and not in_quick:
            continue
        if engine == "ray" and not have_ray:
            rows.append(dict(label=label, engine=engine, workers=workers, skipped="ray is not installed"))
            continue
        out = out_dir / "library-out-{}-{}-{}".format(engine, workers, "perfile" if extra else "persistent")
        shutil.rmtree(out, ignore_errors=True)
        r = run_library(lib, out, engine, workers, extra)
        r.update(label=label, engine=engine, workers=workers, out=str(out))
        if base is None:
            base = r
        else:
            same = [p for p, o in base["outputs"].items()
                    if p in r["outputs"] and (Path(base["out"]) / o).read_bytes() == (out / r["outputs"][p]).read_bytes()]
            r["identical"] = len(same)
        print("  {:<24} {:>5} x{}: {:7.1f} s, {:5.1f} files/min, {} done, {} failed".format(
            label, engine, workers, r["seconds"], 60 * r["files"] / r["seconds"], r["done"], len(r["failed"])),
            flush=True)
        rows.append(r)
    return dict(files=files, quick=quick, rows=rows, cpus=os.cpu_count(), load=load, load_end=os.getloadavg()[0])


def report_lines(result):
    rows = [r for r in result["rows"] if "seconds" in r]
    if not rows:
        return []
    base = rows[0]
    rate = lambda r: 60.0 * r["files"] / r["seconds"]  # noqa: E731
    lines = ["## Libraries: files per minute ({})".format("quick, generated files only" if result["quick"] else
                                                          "shared, real/ and generated files"), "",
             "`unwrap.py LIBRARY/ OUT/ --auto-seams --force --jobs N` on {} files ({} cores, load average {:.1f} "
             "at the start, {:.1f} at the end), each run a fresh command timed start to exit, worker start-up included. One process "
             "per file is `--max-files-per-worker 1`, what the batch script did before persistent workers. "
             "Outputs are compared byte for byte with the first row's.".format(
                 result["files"], result["cpus"], result["load"], result.get("load_end", result["load"])), "",
             "| run | engine | workers | seconds | files/min | × first row | done | failed | same bytes |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        if "skipped" in r:
            lines.append("| {} | {} | {} | skipped: {} | | | | | |".format(r["label"], r["engine"], r["workers"],
                                                                        r["skipped"]))
            continue
        lines.append("| {} | {} | {} | {:.1f} | {:.1f} | {:.2f}× | {} | {} | {} |".format(
            r["label"], r["engine"], r["workers"], r["seconds"], rate(r), rate(r) / rate(base), r["done"],
            len(r["failed"]), "-" if r is base else "{}/{}".format(r.get("identical", 0), base["done"])))
    failed = sorted({p for r in rows for p in r["failed"]})
    if failed:
        lines += ["", "Failed in some run: " + ", ".join(failed) + "."]
    return lines


if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(HERE.parent / "out" / "bench"))
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    res = run(a.out, a.quick)
    print("\n".join(report_lines(res)))
