"""The extension as a user gets it: built by Blender's blender_ext.py, installed from the zip with
extensions.package_install_files under an isolated HOME, enabled, and run from the installed copy.
"""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from blender_helpers import REPO, run_in_blender

pytest.importorskip("bpy", reason="bpy (Blender as a Python module) is not installed")


@pytest.fixture(scope="module")
def extension_zip(tmp_path_factory):
    wheels = sorted((REPO / "dist").glob("arappp-*.whl"))
    if not wheels:
        pytest.skip("no arappp wheel in dist/ (run `make wheel`)")
    out = tmp_path_factory.mktemp("ext")
    proc = subprocess.run([sys.executable, str(REPO / "blender_scripts" / "build_extension.py"),
                           "--wheel-dir", str(REPO / "dist"), "--output-dir", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Success parsing TOML" in proc.stdout  # blender_ext.py validate ran
    return Path(proc.stdout.strip().splitlines()[-1])


def test_zip_layout(extension_zip):
    assert extension_zip.name == "arap_pp_uv-0.1.0-linux_x64.zip"
    with zipfile.ZipFile(extension_zip) as zf:
        names = zf.namelist()
        manifest = zf.read("blender_manifest.toml").decode()
    assert "__init__.py" in names and "operators.py" in names
    wheels = [n for n in names if n.startswith("wheels/arappp-") and n.endswith(".whl")]
    assert len(wheels) == 1
    assert wheels[0] in manifest
    assert 'platforms = ["linux-x64"]' in manifest
    assert not any("__pycache__" in n for n in names)


INSTALL = r"""
import importlib.abc, importlib.machinery, os, sys
ISO = os.path.realpath(os.environ["BLENDER_USER_RESOURCES"])

class OnlyInstalledArappp(importlib.abc.MetaPathFinder):
    # The venv has arappp too; hide it so only the wheel the extension installed can be imported.
    def find_spec(self, name, path=None, target=None):
        if name != "arappp":
            return None
        dirs = [p for p in sys.path if os.path.realpath(p).startswith(ISO)]
        spec = importlib.machinery.PathFinder.find_spec(name, dirs)
        if spec is None:
            raise ModuleNotFoundError("arappp is not importable from the installed extension", name=name)
        return spec
sys.meta_path.insert(0, OnlyInstalledArappp())

import bpy, bmesh
from blender_helpers import *
r = bpy.ops.extensions.package_install_files(filepath={zip!r}, repo='user_default', enable_on_install=True)
addon_id = "bl_ext.user_default.arap_pp_uv"
enabled = addon_id in bpy.context.preferences.addons
mod = sys.modules.get(addon_id + ".operators")
runs = record_runs(addon_id)
import arappp
prefs = bpy.context.preferences.addons[addon_id].preferences
prefs.weights = 'cotan'          # a preference default the operator must pick up
ob = suzanne_with_seams()
enter_edit([ob])
status = bpy.ops.uv.arappp_unwrap()
summary_on = dict(runs.last)
prefs.show_distortion_summary = False
print("SECOND RUN")
bpy.ops.uv.arappp_unwrap()
bpy.ops.object.mode_set(mode='OBJECT')
flipped, finite = flipped_and_finite(ob)
emit(dict(install=sorted(r), enabled=enabled, op_file=mod.__file__ if mod else None,
          arappp_file=arappp.__file__, iso=ISO, status=sorted(status), flipped=flipped, finite=finite,
          summary=summary_on, weights_used=runs.last["options"]["weights"] if runs.last else None,
          has_prefs=hasattr(prefs, "show_distortion_summary")))
"""


def test_install_enable_and_run_from_zip(extension_zip, tmp_path):
    res, out = run_in_blender(INSTALL.replace("{zip!r}", repr(str(extension_zip))), tmp_path)
    assert res["install"] == ["FINISHED"]
    assert res["enabled"]
    iso = res["iso"]
    # The operator and the solver both come from the installed copy, not from this checkout.
    assert res["op_file"].startswith(iso) and "user_default/arap_pp_uv" in res["op_file"]
    assert res["arappp_file"].startswith(iso)
    assert not res["op_file"].startswith(str(REPO))
    assert res["status"] == ["FINISHED"]
    assert res["finite"] and res["flipped"] == 0
    assert res["summary"]["islands"] > 1 and res["summary"]["failed"] == []
    assert res["weights_used"] == "cotan"
    assert res["has_prefs"]
    first, second = out.split("SECOND RUN")
    status_lines = [l for l in first.splitlines() if l.startswith("Info: ARAP++: ")]
    assert len(status_lines) == 1 and " islands, 500 faces" in status_lines[0]
    assert "area distortion" in status_lines[0]
    # The preference switch takes the distortion summary out of the status line.
    second_lines = [l for l in second.splitlines() if l.startswith("Info: ARAP++: ")]
    assert len(second_lines) == 1 and "distortion" not in second_lines[0] and "flipped" in second_lines[0]
