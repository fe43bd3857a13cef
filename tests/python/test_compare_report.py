"""The comparison report states what its own results say (blender_scripts/compare_report.py; no bpy).

The report is built from a small synthetic results dict, the shape compare.py writes to results.json.
"""

import copy
import sys

import pytest

from blender_helpers import REPO

sys.path.insert(0, str(REPO / "blender_scripts"))
import compare_report as cr  # noqa: E402

RIVALS = ("Blender ANGLE_BASED", "Blender CONFORMAL", "Blender MINIMUM_STRETCH", "xatlas")


def row(method, area, angle=0.1, l2=1.1, flipped=0, seconds=0.5, group="Blender", **kw):
    r = dict(method=method, group=group, area=area, angle=angle, l2_stretch=l2, flipped=flipped, seconds=seconds,
             finite=True, degenerate=0, islands=1, note="")
    if method == "xatlas":
        r["chart_flips"] = dict(charts=40, mirrored_charts=3, folds=0, charts_with_folds=0, raw_flipped=12)
    r.update(kw)
    return r


def mesh(name, arappp_area, rival_areas, extra=()):
    rows = [row("ARAP++ (operator)", arappp_area, group="ARAP++")]
    rows += [row(m, a) for m, a in zip(RIVALS, rival_areas)]
    rows += list(extra)
    return dict(mesh=name, vertices=100, faces=180, boundary_loops=1, note="", planar=False, layout=False, rows=rows)


def results(meshes):
    return dict(bpy="5.0.1", arappp="0.0.test", operator="source", shared_meshes=None, only=None, seconds=12.0,
                table1_meshes=["nefertiti", "three_peaks", "gen_bumps"], table2_meshes=["gen_bumps"],
                table4_meshes=["gen_peak"], meshes=meshes, paper_table1={}, paper_table2={})


def section(md, heading):
    start = md.index(heading)
    nxt = md.find("\n## ", start + 1)
    return md[start:nxt if nxt >= 0 else len(md)]


WINS = mesh("wins_here", 0.10, (0.30, 0.40, 0.20, 0.50))
# ARAP++ loses area to MINIMUM_STRETCH (0.15 < 0.25) and to xatlas (0.12) on this one mesh only.
LOSES = mesh("loses_here", 0.25, (0.50, 0.60, 0.15, 0.12))


def test_report_names_the_mesh_where_arappp_loses():
    md = cr.build_report(results([WINS, LOSES]))
    versus = section(md, "## Where ARAP++ wins and where it does not")
    ms = section(versus, "### ARAP++ against Blender MINIMUM_STRETCH")
    ms = ms[:ms.find("### ", 4)]
    assert "area: ARAP++ lower on 1 of 2 meshes; higher on **loses_here** (0.2500 against 0.1500)" in ms
    xa = versus[versus.index("### ARAP++ against xatlas"):]
    assert "higher on **loses_here** (0.2500 against 0.1200)" in xa
    # Where it wins, the mesh is not listed as a loss.
    ab = section(versus, "### ARAP++ against Blender ANGLE_BASED")
    assert "area: ARAP++ lower on 2 of 2 meshes." in ab
    assert "strictly lower area distortion than each of" not in md
    assert "Nowhere" not in md
    assert "does not have the lowest area distortion against every method" in versus


def test_report_claims_a_clean_sweep_only_when_the_run_shows_one():
    md = cr.build_report(results([WINS]))
    assert "On every mesh of this run ARAP++ has a strictly lower area distortion than each of" in md
    # One flipped face in ARAP++'s map withdraws the claim and names the mesh.
    flipped = copy.deepcopy(WINS)
    flipped["rows"][0]["flipped"] = 3
    md = cr.build_report(results([flipped]))
    assert "strictly lower area distortion than each of" not in md
    assert "not on wins_here (3 flipped faces)" in md


def test_every_rival_has_its_own_wins_and_losses():
    versus = section(cr.build_report(results([WINS, LOSES])), "## Where ARAP++ wins and where it does not")
    for rival in RIVALS:
        block = versus[versus.index("### ARAP++ against " + rival):]
        for label in ("area", "angle", "L2 stretch"):
            assert "- {}: ARAP++ lower on".format(label) in block, (rival, label)


def test_a_failed_rival_is_not_counted_as_a_win():
    failed = mesh("rival_failed", 0.10, (0.30, 0.40, 0.20, 0.50))
    failed["rows"][3] = dict(method="Blender MINIMUM_STRETCH", group="Blender", error="RuntimeError: boom")
    md = cr.build_report(results([failed]))
    block = section(md, "## Where ARAP++ wins and where it does not")
    block = block[block.index("### ARAP++ against Blender MINIMUM_STRETCH"):]
    assert "area: ARAP++ lower on 0 of 1 meshes; not compared on rival_failed" in block
    assert "RuntimeError: boom" in block
    assert "strictly lower area distortion than each of" not in md


def test_empty_tables_say_why_and_nothing_is_quoted_from_meshes_not_run():
    md = cr.build_report(results([WINS, LOSES]))
    t1 = section(md, "## Paper Table 1")
    assert "No rows: Table 1 runs on nefertiti, three_peaks, gen_bumps, and this run has none of them." in t1
    t2 = section(md, "## Paper Table 2")
    assert "No rows: Table 2 runs on gen_bumps" in t2
    t4 = section(md, "## Paper Table 4")
    assert "No rows: Table 4 runs on gen_peak" in t4
    # The old fixed text quoted these meshes whatever the run held.
    other = section(md, "## Other measurements of this run")
    for absent in ("mushroom", "pig", "camelhead", "lion", "bump-domain", "triceratops"):
        assert absent not in other, absent


def test_observations_are_computed_from_the_rows():
    plain = row("ARAP++ no_flip=False (plain)", 0.2, flipped=7, seconds=0.1, group="ARAP++ variant")
    default = row("ARAP++ (arappp.unwrap)", 0.12, seconds=0.4, group="ARAP++")
    theta = row("ARAP++ stretch θ=1", 0.3, flipped=5, group="ARAP++ variant")
    m = mesh("folds_plain", 0.10, (0.30, 0.40, 0.20, 0.50), extra=(plain, default, theta))
    other = section(cr.build_report(results([m, LOSES])), "## Other measurements of this run")
    assert "Plain ARAP++ (`no_flip=False`) folds on 1 of 2 meshes: folds_plain (7 flipped, the flip-free " \
           "default has none (4.0× the plain solve's 0.100 s))." in other
    assert "θ = 1 (`no_flip=False`): a fold-free map on 0 of 1 meshes; not on folds_plain (5 flipped faces)." in other
    assert "xatlas laid out 6 of its 80 charts mirrored" in other


def test_filled_tables_have_rows():
    data = results([WINS])
    m = dict(angle=0.1, area=0.2, flipped=0, seconds=0.01, iterations=3)
    data["paper_table1"] = {"wins_here": {w: dict(m, area=0.1 * (i + 1)) for i, w in enumerate(cr.WEIGHTS)}}
    data["paper_table2"] = {"wins_here": {"ARAP": {"1": m, "2": m, "3": dict(m, area=0.3)},
                                          "ARAP++": {"1": m, "2": m, "3": dict(m, area=0.25)}}}
    md = cr.build_report(data)
    t1 = section(md, "## Paper Table 1")
    assert "No rows" not in t1
    assert "wins_here: area ranking mean_value < cotan < shape_preserving < intrinsic < uniform." in t1
    t2 = section(md, "## Paper Table 2")
    assert "| wins_here | ARAP++ | 3 | 0.100 | 0.250 | 0 | 0.0100 |" in t2
    assert "wins_here, 3 iterations: area ARAP 0.3000, ARAP++ 0.2500: ARAP++ lower." in t2


def test_iteration_note_reads_the_history_not_its_length():
    arappp = pytest.importorskip("arappp")
    import compare  # blender_scripts/compare.py: bpy is only imported in main()
    import mesh_sets as ms
    V, F = ms.heightfield(12, "bumps")
    r = arappp.unwrap(V, F)
    note = compare.iteration_note(r)
    assert note == "largest island: {} local/global iteration(s)".format(r.history[-1]["iteration"])
    assert r.history[-1]["iteration"] >= 1, r.history


def test_a_loss_at_rounding_level_shows_digits_that_differ():
    # A planar mesh: both maps are exact up to float32 storage; "0.0000 against 0.0000" would read as a tie.
    flat = mesh("flat", 2.31e-6, (1.46e-6, 1.49e-6, 0.5, 0.5))
    md = cr.build_report(results([flat]))
    assert "higher on **flat** (2.310e-06 against 1.460e-06)" in md


def chart_row(method, charts, area, seam, seconds, overlapping=0, mirrored=0, l2max=1.05):
    return dict(method=method, charts=charts, area=area, angle=0.05, l2_stretch=1.01, flipped=0, finite=True,
                max_chart_l2=l2max, overlapping=overlapping, mirrored=mirrored, seam_length=seam, seconds=seconds,
                note="")


def test_auto_seams_section_names_each_goal_missed_and_only_those():
    data = results([mesh("m", 0.1, (0.2, 0.2, 0.2, 0.2))])
    data["auto_seams_bounds"] = dict(l2=1.1, area=0.07)
    data["auto_seams"] = [
        dict(mesh="good", faces=1000, note="", rows=[chart_row("ARAP++ Auto Seams", 5, 0.04, 9.0, 0.2),
                                                     chart_row("xatlas", 30, 0.05, 12.0, 0.4)]),
        dict(mesh="slow_and_many", faces=1000, note="", rows=[chart_row("ARAP++ Auto Seams", 12, 0.04, 9.0, 2.0),
                                                              chart_row("xatlas", 30, 0.02, 12.0, 0.4)]),
    ]
    text = "\n".join(cr.auto_seams_section(data))
    misses = text.split("Where Auto Seams misses a goal in this run:")[1]
    assert "good" not in misses
    assert "slow_and_many" in misses
    assert "12 charts, more than a third of xatlas's 30" in misses
    assert "area 0.0400 over 1.5x xatlas's 0.0200" in misses
    assert "2.00 s against xatlas's 0.40 s" in misses
    assert "met every goal" not in text


def test_auto_seams_section_says_why_it_is_empty():
    data = results([])
    text = "\n".join(cr.auto_seams_section(data))
    assert "No closed model was run" in text
