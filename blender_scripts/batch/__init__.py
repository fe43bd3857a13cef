# SPDX-License-Identifier: GPL-3.0-or-later
"""The batch tool behind ``blender_scripts/unwrap.py``, one module per concern:

- ``cli``: the command's arguments, single-file and library mode, stdout and exit status;
- ``fileio``: reading meshes and seam files into Blender, writing the result (temporary name, then rename);
- ``job``: one file's unwrap through the add-on, its metrics and its verdict (the record);
- ``worker``: a persistent Blender process that runs many jobs, clearing its scene between them;
- ``manifest``: ``OUT/manifest.jsonl``, what a library run did per file, read back to resume;
- ``engines``: the library run, its files spread over local worker processes or Ray actors;
- ``report``: the table, the JSON, the progress bar and the summary.
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS_DIR = HERE.parent
REPO = SCRIPTS_DIR.parent
ADDON_DIR = REPO / "addon"
MESH_EXTS = (".obj", ".ply", ".gltf", ".glb", ".blend", ".off")
OUT_EXTS = (".blend", ".obj", ".glb", ".gltf", ".ply")


class BatchError(Exception):
    """What went wrong with one file (unreadable, not a mesh, refused by the operator): reported as
    one line naming the file, never as a traceback."""
