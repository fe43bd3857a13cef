# SPDX-License-Identifier: GPL-3.0-or-later
"""UV fingerprints: one SHA-256 of the UV array's bytes per test mesh, to show that a refactor leaves every
UV byte-identical.

    python blender_scripts/uv_fingerprint.py --out before.json      # before a change
    python blender_scripts/uv_fingerprint.py --check before.json    # after it: exit 1 naming what changed

Meshes: generated ones (height fields, a grid with holes, a sphere and a torus cut by auto_cut) and, when
``../shared/meshes`` is present, every mesh there and in ``real/`` (closed ones with their seam file or with
``auto_cut=True``). Each is unwrapped by ``arappp.unwrap`` at its defaults. ``--operator`` adds the add-on
operator's per-corner UVs (through bpy, defaults plus Auto-Cut on closed meshes) on a few of them.

A mesh whose unwrap raises is fingerprinted by its error's type and text, so a change in what fails shows
up too.
"""

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

import mesh_sets as ms  # noqa: E402
import unwrap_methods as um  # noqa: E402
import meshes as ct  # noqa: E402

OPERATOR_MESHES = ("gen_bumps", "gen_holes", "gen_grid_hole", "gen_sphere", "shared/blob-closed", "shared/lion", "real/spot",
                   "gen_torus auto_seams", "real/spot auto_seams")


def meshes():
    """(name, V, F, unwrap kwargs) for every mesh, generated first."""
    out = [(m.name, m.V, m.F, {}) for m in ms.generated_meshes()]
    out.append(("gen_bump24",) + ct.height_field(24, 24) + ({},))
    out.append(("gen_grid_hole",) + ct.grid_with_hole(12) + ({},))
    out.append(("gen_l_disk",) + ct.l_shaped_disk() + ({},))
    out.append(("gen_sphere",) + ct.sphere(3) + ({"auto_cut": True},))
    if ms.SHARED_MESHES.is_dir():
        for m in ms.shared_meshes():
            closed = m.boundary_loops == 0
            kw = {"seams": m.seams} if m.seams is not None else ({"auto_cut": True} if closed else {})
            out.append(("shared/" + m.name, m.V, m.F, kw))
    # closed_meshes() is real/ (when present) and the generated torus.
    for m in ms.closed_meshes():
        prefix = "" if m.name.startswith("gen_") else "real/"
        out.append((prefix + m.name, m.V, m.F, {"auto_cut": True}))
        out.append((prefix + m.name + " auto_seams", m.V, m.F, {"auto_seams": True}))
    return out


def digest(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def core_fingerprints(selected):
    import arappp
    res = {}
    for name, V, F, kw in selected:
        try:
            r = arappp.unwrap(V, F, **kw)
            res[name] = digest(r.uv)
        except Exception as e:  # the failure itself is part of the behaviour being fingerprinted
            res[name] = "error:" + digest(np.frombuffer("{}: {}".format(type(e).__name__, e).encode(), np.uint8))
        print("{:<28} {}".format(name, res[name]), flush=True)
    return res


def operator_fingerprints(selected):
    um.ensure_operator()
    res = {}
    for name, V, F, kw in selected:
        if name not in OPERATOR_MESHES:
            continue
        um.clear_scene()
        ob = um.bpy_object(name, V, F, kw.get("seams"))
        opts = {"auto_seams": True} if kw.get("auto_seams") else {"auto_cut": bool(kw.get("auto_cut", False))}
        uv, _, summary = um.operator_unwrap(ob, F, **opts)
        key = "operator/" + name
        res[key] = digest(uv) if "FINISHED" in summary["status"] else "status:" + ",".join(summary["status"])
        print("{:<28} {}".format(key, res[key]), flush=True)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", help="write the fingerprints to this JSON file")
    ap.add_argument("--check", help="compare against this JSON file; exit 1 naming every mesh that changed")
    ap.add_argument("--operator", action="store_true", help="also the add-on operator's UVs, through bpy")
    ap.add_argument("--only", nargs="*", help="only these mesh names")
    args = ap.parse_args(argv)

    selected = [m for m in meshes() if not args.only or m[0] in args.only]
    fp = core_fingerprints(selected)
    if args.operator:
        fp.update(operator_fingerprints(selected))
    if args.out:
        Path(args.out).write_text(json.dumps(fp, indent=1, sort_keys=True) + "\n")
    if args.check:
        want = json.loads(Path(args.check).read_text())
        changed = sorted(k for k in fp if k in want and want[k] != fp[k])
        new = sorted(k for k in fp if k not in want)
        missing = sorted(k for k in want if k not in fp and (not args.only or k in args.only))
        for k in changed:
            print("CHANGED {}".format(k))
        for k in missing:
            print("MISSING {} (in {} but not measured now)".format(k, args.check))
        for k in new:
            print("NEW {} (not in {})".format(k, args.check))
        same = len(fp) - len(changed) - len(new)
        print("{} identical, {} changed, {} missing, {} new".format(same, len(changed), len(missing), len(new)))
        return 1 if changed or missing else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
