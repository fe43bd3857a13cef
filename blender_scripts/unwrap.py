# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch UV unwrapping of a file or a whole library with the ARAP++ operator's run; ``--help`` says how.

    blender --background --python blender_scripts/unwrap.py -- IN OUT [options]
    python blender_scripts/unwrap.py IN OUT [options]          # with the bpy module
    python blender_scripts/unwrap.py LIBRARY/ OUT/ [--jobs N] [--engine ray]

The code lives in the ``batch`` package beside this file (see its ``__init__``). The names other scripts
use (the importers, seams, writers and add-on loading) are re-exported here.
"""

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from batch import ADDON_DIR, MESH_EXTS, OUT_EXTS, BatchError  # noqa: E402,F401
from batch.cli import claim_stdout, main, parse_args, script_args  # noqa: E402,F401
from batch.fileio import (blender_error, check_input, check_output, clear_scene, import_mesh, mark_seams,  # noqa: E402,F401
                          read_off, read_selection_seams, suzanne_with_seams, vertex_map, write_layout, write_output)
from batch.job import addon_package, ensure_operator, failure, mesh_metrics, run_one, run_operator  # noqa: E402,F401
from batch.report import json_safe, print_table, write_metrics  # noqa: E402,F401

if __name__ == "__main__":
    code = main()
    if "--" in sys.argv:
        # Inside the Blender binary sys.exit would be swallowed as a script error; exit explicitly.
        sys.stdout.flush()
        os._exit(code)
    sys.exit(code)
