# SPDX-License-Identifier: GPL-3.0-or-later
"""ARAP++ against Blender's unwraps, xatlas and the baselines, and the paper's tables redone.

    .venv/bin/python blender_scripts/compare.py [--out out/compare] [--only NAME ...] [--no-layouts] [--quick]

One headless bpy session over every mesh in ../shared/meshes (skipped with a message when absent), a few
generated height fields and Suzanne with seams. Every method's UVs are gathered per face corner and
measured by the same code (uv_measure.measure -> arappp.distortion). Writes report.md, plots and UV
layout pictures to out/compare/. ``--quick`` (what ``make test`` runs) goes down every code path of the full
run on small generated meshes only: a height field (Tables 1 and 2), one with holes, one with a tall peak
(Table 4) and a closed torus that the automatic cut opens (Auto Seams, and Table 2 on a cut mesh).
"""

import argparse
import json
import sys
import time
import traceback
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mesh_sets as ms  # noqa: E402
import unwrap_methods as um  # noqa: E402
import uv_measure as uvm  # noqa: E402
from compare_report import HEADLINE, THETAS, WEIGHTS, build_report, by_method, valid  # noqa: E402

LAYOUT_METHODS = HEADLINE + ("ARAP++ stretch θ=-0.2",)

def log(*a):
    print(*a, flush=True)


# ---- running every method on one mesh ------------------------------------------------------------

class Row(dict):
    pass


def record(rows, mesh, method, group, fn, keep_uv=False):
    """Run fn() -> (uv, seconds, note) and measure it; a failure becomes a row with its error."""
    try:
        uv, sec, note = fn()
        m = uvm.measure(mesh.V, mesh.F, uv)
        row = Row(method=method, group=group, seconds=sec, note=note or "", **m)
        if method == "xatlas":
            cf = uvm.chart_flips(mesh.V, mesh.F, uv)
            row["chart_flips"] = cf
            row["note"] = ("{charts} charts (its own cut); {raw_flipped} faces reversed, all in {mirrored_charts} "
                           "mirrored charts; {folds} folds within charts".format(**cf))
        if keep_uv or method in LAYOUT_METHODS:
            row["uv"] = uv
    except Exception as ex:  # a method that cannot handle a mesh is a result too
        row = Row(method=method, group=group, error="{}: {}".format(type(ex).__name__, str(ex).splitlines()[0][:200]))
    rows.append(row)
    log("  {:<34} {}".format(method, fmt_row(row)))
    return row


def fmt_row(r):
    if "error" in r:
        return "error: " + r["error"]
    return "angle {:.4f} area {:.4f} L2 {:.4f} flipped {} {:.3f}s {}".format(
        r["angle"], r["area"], r["l2_stretch"], r["flipped"], r["seconds"], r.get("note", ""))


def iteration_note(r):
    """What the largest island's history says: its last record's iteration number, not the record count
    (a filled-hole island, for one, keeps only its final record)."""
    if not r.history:
        return "no iteration record (the map returned is not an iterate of the solver)"
    return "largest island: {} local/global iteration(s)".format(r.history[-1]["iteration"])


def run_mesh(mesh):
    import arappp
    V, F = mesh.V, mesh.F
    rows = []
    multi = mesh.boundary_loops > 1
    if mesh.boundary_loops == 0 and mesh.seams is None:
        r = arappp.unwrap(V, F, auto_cut=True)
        mesh.seams = np.concatenate([isl.auto_seams for isl in r.islands]).astype(np.int64)
        mesh.note += " ({} seam edges, length {:.3g})".format(
            len(mesh.seams), sum(isl.auto_seam_length for isl in r.islands))
    seams = mesh.seams
    ob = um.bpy_object(mesh.name, V, F, seams)

    for method in um.BLENDER_METHODS:
        record(rows, mesh, "Blender " + method, "Blender",
               lambda: um.blender_unwrap(ob, F, method) + ("",))
    record(rows, mesh, "xatlas", "other", lambda: um.run_xatlas(V, F) + ("",))

    def op():
        uv, sec, summ = um.addon_unwrap(ob, F)
        return uv, sec, "{} island(s)".format(summ.get("islands"))
    record(rows, mesh, "ARAP++ (operator)", "ARAP++", op)

    def api(**opts):
        def go():
            r, sec = um.run_arappp(V, F, seams, **opts)
            return r.uv, sec, iteration_note(r)
        return go
    record(rows, mesh, "ARAP++ (arappp.unwrap)", "ARAP++", api())
    record(rows, mesh, "ARAP++ no_flip=False (plain)", "ARAP++ variant", api(no_flip=False))
    record(rows, mesh, "ARAP++ 3 it.", "ARAP++ variant", api(max_iterations=3, tolerance=0.0))
    # How far the default stopping rule (5 iterations, tolerance 1e-3) is from convergence.
    record(rows, mesh, "ARAP++ 30 it.", "ARAP++ variant", api(max_iterations=30, tolerance=0.0))
    # Variants run plain (no_flip=False): where the plain map folds, the no-flip path replaces it by a
    # fallback that is the same whatever the weights or fitting (measured: identical metrics for all
    # five weights on mushroom, pig and triceratops), which would hide the variant's own effect.
    for w in WEIGHTS[1:]:
        record(rows, mesh, "ARAP++ weights={} (plain)".format(w), "ARAP++ variant", api(weights=w, no_flip=False))
    for fit in ("conformal", "authalic"):
        record(rows, mesh, "ARAP++ fitting={} (plain)".format(fit), "ARAP++ variant",
               api(fitting=fit, no_flip=False))
    for th in THETAS:
        # no_flip=False: with the default flip-free path the core searches θ itself, so θ would not be literal.
        record(rows, mesh, "ARAP++ stretch θ={:g}".format(th), "ARAP++ variant",
               api(stretch_theta=th, no_flip=False))
    if multi:
        record(rows, mesh, "ARAP++ holes=lscm_init (approach 1)", "ARAP++ variant", api(holes="lscm_init"))
        record(rows, mesh, "ARAP++ holes=lscm_init, no_flip=False", "ARAP++ variant",
               api(holes="lscm_init", no_flip=False))
        record(rows, mesh, "ARAP++ holes=virtual_nodes, no_flip=False", "ARAP++ variant",
               api(holes="virtual_nodes", no_flip=False))

    def base(fn, **opts):
        def go():
            r, uv, sec, _ = um.run_baseline(fn, V, F, seams, **opts)
            return uv, sec, ""
        return go
    record(rows, mesh, "ARAP (Liu 2008)", "baseline", base(arappp.arap))
    record(rows, mesh, "LSCM", "baseline", base(arappp.lscm))
    return rows


# ---- Auto Seams on closed models -----------------------------------------------------------------

AUTO_SEAMS_METHODS = ("ARAP++ Auto Seams", "ARAP++ auto_cut", "xatlas", "Smart UV Project")


def auto_seams_rows(mesh):
    """Each way to unwrap a closed model without an artist's seams, measured alike: charts, distortion,
    overlap, mirroring, seam length and seconds."""
    V, F = mesh.V, mesh.F
    ob = um.bpy_object(mesh.name, V, F)

    def api(**opts):
        def go():
            r, sec = um.run_arappp(V, F, **opts)
            return r.uv, sec, "{} chart(s)".format(len(r.islands))
        return go

    runs = {"ARAP++ Auto Seams": api(auto_seams=True), "ARAP++ auto_cut": api(auto_cut=True),
            "xatlas": lambda: um.run_xatlas(V, F) + ("",), "Smart UV Project": lambda: um.smart_project(ob, F) + ("",)}
    rows = []
    for method in AUTO_SEAMS_METHODS:
        try:
            uv, sec, note = runs[method]()
            row = Row(method=method, seconds=sec, note=note, **uvm.measure(V, F, uv), **uvm.chart_report(V, F, uv))
        except Exception as ex:
            row = Row(method=method, error="{}: {}".format(type(ex).__name__, str(ex).splitlines()[0][:200]))
        rows.append(row)
        log("  {:<30} {}".format(method, row.get("error") or "{charts} charts area {area:.4f} L2 max {max_chart_l2:.3f} "
                                 "overlapping {overlapping} mirrored {mirrored} seams {seam_length:.2f} {seconds:.2f}s"
                                 .format(**row)))
    return rows


# ---- the paper's tables --------------------------------------------------------------------------

def paper_table1(meshes):
    """Table 1: five weights, exactly 3 iterations, isometric, plain ARAP++ (no_flip=False) as in the paper."""
    out = {}
    for mesh in meshes:
        res = {}
        for w in WEIGHTS:
            r, sec = um.run_arappp(mesh.V, mesh.F, mesh.seams, weights=w, max_iterations=3, tolerance=0.0,
                                   no_flip=False)
            m = uvm.measure(mesh.V, mesh.F, r.uv)
            m["iterations"] = r.history[-1]["iteration"] if r.history else 0
            res[w] = m
        out[mesh.name] = res
    return out


def paper_table2(meshes):
    import arappp
    out = {}
    for mesh in meshes:
        res = {}
        for k in (1, 2, 3):
            r, uv, sec, _ = um.run_baseline(arappp.arap, mesh.V, mesh.F, mesh.seams, max_iterations=k, tolerance=0.0)
            m = uvm.measure(mesh.V, mesh.F, uv)
            m["seconds"], m["iterations"] = sec, r.history[-1]["iteration"] if r.history else 0
            res.setdefault("ARAP", {})[str(k)] = m
            r, sec = um.run_arappp(mesh.V, mesh.F, mesh.seams, max_iterations=k, tolerance=0.0, no_flip=False)
            m = uvm.measure(mesh.V, mesh.F, r.uv)
            m["seconds"], m["iterations"] = sec, r.history[-1]["iteration"] if r.history else 0
            res.setdefault("ARAP++", {})[str(k)] = m
        out[mesh.name] = res
    return out


# ---- plots -----------------------------------------------------------------------------------------

def plots(results, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    for mesh, rows in results:
        ok = [r for r in rows if "error" not in r and r.get("finite")]
        fig, axes = plt.subplots(1, 3, figsize=(16, max(4, 0.28 * len(ok) + 1)), sharey=True)
        names = [r["method"] for r in ok]
        yy = np.arange(len(ok))
        colors = ["#d08030" if r["group"] == "Blender" else "#3070c0" if r["group"] == "ARAP++" else
                  "#80a0d0" if r["group"] == "ARAP++ variant" else "#60a060" for r in ok]
        for ax, key, title in zip(axes, ("angle", "area", "l2_stretch"), ("angle", "area", "L2 stretch")):
            vals = [r[key] for r in ok]
            ax.barh(yy, vals, color=colors)
            for y, r in zip(yy, ok):
                if r["flipped"] and not (r["method"] == "xatlas" and r["chart_flips"]["folds"] == 0):
                    ax.text(0, y, " {} flipped".format(r["flipped"]), va="center", fontsize=7, color="red")
            ax.set_title(title)
            if key == "l2_stretch":
                ax.set_xscale("log")
        axes[0].set_yticks(yy)
        axes[0].set_yticklabels(names, fontsize=8)
        axes[0].invert_yaxis()
        fig.suptitle("{} ({} faces): distortion per method (lower is better)".format(mesh.name, len(mesh.F)))
        fig.tight_layout()
        p = out / "bars_{}.png".format(mesh.name)
        out.mkdir(parents=True, exist_ok=True)  # out/ is shared; it may have been cleaned meanwhile
        fig.savefig(p, dpi=90)
        plt.close(fig)
        files.append(p)
    # Trade-off scatter: one point per (mesh, headline method); ARAP++ variants in light blue.
    fig, ax = plt.subplots(figsize=(10, 8))
    cmap = plt.get_cmap("tab10")
    methods = list(HEADLINE) + ["ARAP++ variants"]
    planar = []
    for mesh, rows in results:
        lscm = by_method(rows).get("LSCM")
        if lscm is not None and "error" not in lscm and lscm["area"] < 1e-4:
            planar.append(mesh.name)  # a plane: every exact method sits at ~0, off any log scale
            continue
        for r in rows:
            if "error" in r or not r.get("finite") or not valid(r):
                continue
            if r["method"] in HEADLINE:
                i = HEADLINE.index(r["method"])
            elif r["group"] == "ARAP++ variant":
                i = len(HEADLINE)
            else:
                continue
            ax.scatter(r["angle"], r["area"], color=cmap(i % 10) if i < len(HEADLINE) else "#b0c8e8",
                       s=30 if i < len(HEADLINE) else 10, zorder=3 if i < len(HEADLINE) else 2,
                       label=methods[i])
    h, lab = ax.get_legend_handles_labels()
    uniq = dict(zip(lab, h))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("angle distortion (rad)")
    ax.set_ylabel("area distortion")
    ax.set_title("Angle–area trade-off, every mesh (fold-free maps only{})".format(
        "; planar {} left out".format(", ".join(planar)) if planar else ""))
    fig.tight_layout()
    p = out / "tradeoff.png"
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=100)
    plt.close(fig)
    files.append(p)
    return files


def layouts(mesh, rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    import arappp
    shown = [r for r in rows if r["method"] in LAYOUT_METHODS and "uv" in r]
    if not shown:
        return None
    n = len(shown)
    cols = 4
    nrows = (n + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 4.4 * nrows), squeeze=False)
    norm = matplotlib.colors.Normalize(-2, 2)
    cmap = plt.get_cmap("RdBu_r")
    for ax in axes.ravel():
        ax.axis("off")
    for ax, r in zip(axes.ravel(), shown):
        uv = r["uv"]
        uvn, _ = uvm.equalize_island_scales(mesh.V, mesh.F, uv)
        lr = uvm.per_face_area_log_ratio(mesh.V, mesh.F, uvn)
        flipped = arappp.face_distortion(mesh.V, mesh.F, uv).flipped
        col = cmap(norm(np.clip(lr, -2, 2)))
        if r["method"] != "xatlas":  # xatlas's reversed faces are whole mirrored charts
            col[flipped] = (0, 0, 0, 1)
        ax.add_collection(PolyCollection(uv, facecolors=col, edgecolors="none"))
        lo, hi = uv.reshape(-1, 2).min(0), uv.reshape(-1, 2).max(0)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_title("{}\nangle {:.3f} area {:.3f} flipped {}".format(r["method"], r["angle"], r["area"],
                                                                      r["flipped"]), fontsize=9)
    fig.suptitle("{}: per-face area distortion, log2(UV area share / 3D area share): blue = shrunk, red = "
                 "enlarged, white = exact; black = flipped".format(mesh.name), fontsize=10)
    sm = matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=axes.ravel().tolist(), shrink=0.6, label="log2 area ratio")
    p = out / "layout_{}.png".format(mesh.name)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=80)
    plt.close(fig)
    return p


# ---- main ------------------------------------------------------------------------------------------

# The meshes each of the paper's table set-ups runs on, when the run has them.
TABLE1_MESHES = ("nefertiti", "three_peaks", "gen_bumps")
TABLE2_MESHES = ("triceratops", "nefertiti", "mushroom", "gen_bumps")
TABLE4_MESHES = ("mushroom", "lion", "gen_peak")


def is_planar(V):
    """All vertices on one plane, to rounding: the smallest principal extent against the largest."""
    c = np.asarray(V, np.float64) - np.mean(V, axis=0)
    s = np.linalg.svd(c, compute_uv=False)
    return bool(s[0] > 0 and s[-1] <= 1e-9 * s[0])


def _plain(x):
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ms.REPO / "out" / "compare"))
    ap.add_argument("--only", nargs="*", help="only these mesh names")
    ap.add_argument("--no-layouts", action="store_true")
    ap.add_argument("--quick", action="store_true", help="small generated meshes only, every code path (make test)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    import bpy
    import arappp
    where = um.ensure_operator()
    t_start = time.perf_counter()

    meshes = []
    closed = ms.closed_meshes
    if args.quick:
        meshes += ms.generated_meshes(n=17)
        torus = ms.generated_torus(32, 10)
        meshes.append(ms.Mesh(torus.name, torus.V, torus.F, source=torus.source,
                              note="closed, no seam file: cut by arappp auto_cut, the same cut given to every method"))
        closed = lambda: [torus]  # noqa: E731
        table2 = ("gen_torus", "gen_bumps")
    else:
        if ms.SHARED_MESHES.is_dir():
            meshes += ms.shared_meshes()
        else:
            log("compare: {} not found; the shared meshes are skipped, only generated ones run".format(ms.SHARED_MESHES))
        meshes += ms.generated_meshes()
        meshes.append(ms.suzanne_mesh())
        table2 = TABLE2_MESHES
    if args.only:
        meshes = [m for m in meshes if m.name in args.only]

    results = []
    for mesh in meshes:
        log("{} (V={}, F={}, boundary loops={}) {}".format(mesh.name, len(mesh.V), len(mesh.F),
                                                           mesh.boundary_loops, mesh.note))
        um.clear_scene()
        rows = run_mesh(mesh)
        results.append((mesh, rows))

    auto_seams = []
    for mesh in closed():
        if args.only and mesh.name not in args.only:
            continue
        log("auto seams: {} (V={}, F={})".format(mesh.name, len(mesh.V), len(mesh.F)))
        um.clear_scene()
        auto_seams.append(dict(mesh=mesh.name, faces=len(mesh.F), note=mesh.note, rows=auto_seams_rows(mesh)))

    by_name = {m.name: m for m, _ in results}
    log("paper tables")
    t1 = paper_table1([by_name[n] for n in TABLE1_MESHES if n in by_name])
    t2 = paper_table2([by_name[n] for n in table2 if n in by_name])

    log("plots and layouts")
    plots(results, out)
    layout_names = set()
    if not args.no_layouts:
        for mesh, rows in results:
            if layouts(mesh, rows, out):
                layout_names.add(mesh.name)

    data = dict(
        bpy=bpy.app.version_string, arappp=arappp.__version__, operator=where,
        shared_meshes=str(ms.SHARED_MESHES) if ms.SHARED_MESHES.is_dir() and not args.quick else None,
        only=args.only, quick=args.quick,
        table1_meshes=list(TABLE1_MESHES), table2_meshes=list(table2), table4_meshes=list(TABLE4_MESHES),
        meshes=[dict(mesh=m.name, vertices=len(m.V), faces=len(m.F), boundary_loops=m.boundary_loops, note=m.note,
                     planar=is_planar(m.V), layout=m.name in layout_names,
                     rows=[{k: v for k, v in r.items() if k != "uv"} for r in rows]) for m, rows in results],
        paper_table1=t1, paper_table2=t2, auto_seams=auto_seams,
        auto_seams_bounds=dict(l2=arappp.DEFAULT_CHART_L2_BOUND, area=arappp.DEFAULT_CHART_AREA_BOUND))
    data["seconds"] = time.perf_counter() - t_start
    data = json.loads(json.dumps(data, default=_plain))  # the report reads exactly what results.json holds
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(data, indent=1))
    (out / "report.md").write_text(build_report(data))
    log("wrote {}".format(out / "report.md"))
    return 0


if __name__ == "__main__":
    try:
        code = main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
    except Exception:
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.exit(code)
