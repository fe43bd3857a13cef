# SPDX-License-Identifier: GPL-3.0-or-later
"""A worker: one Blender (bpy) process that unwraps many files, one after the other.

``Worker.run(job)`` is the whole of it, and both engines call it: the local engine in a child process
that reads jobs as JSON lines on stdin and answers each with one JSON line on stdout (``serve``), the Ray
engine in an actor. Between files the worker resets Blender to its factory state
(``wm.read_factory_settings``, the state a fresh bpy starts in), so a file sees the same Blender whatever
ran before it, and comes out byte for byte as it does in a process of its own: no leftover objects,
meshes or materials renaming its datablocks, no scene settings from a .blend opened earlier. The add-on
is registered again when the reset dropped it.

While it runs a file the worker keeps ``STATUS_DIR/<worker id>.json`` (its pid, host and the file), so a
person (or a test) can see which process holds which file.
"""

import argparse
import json
import os
import signal
import sys
import time
import traceback
from pathlib import Path

from . import BatchError
from .manifest import worker_identity


def reset_blender(how="factory"):
    """Reset Blender's state between two files: ``factory`` (read the factory settings: the start-up
    scene of a fresh bpy) or ``datablocks`` (remove every object, mesh, material, image, collection, node
    group and action, then purge orphans; scene settings of a .blend opened before stay)."""
    import bpy
    if how == "factory":
        bpy.ops.wm.read_factory_settings()
        return
    if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
        bpy.ops.object.mode_set(mode='OBJECT')
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.images, bpy.data.textures,
                 bpy.data.node_groups, bpy.data.actions, bpy.data.cameras, bpy.data.lights, bpy.data.curves):
        for block in list(coll):
            coll.remove(block)
    for c in list(bpy.data.collections):
        bpy.data.collections.remove(c)
    bpy.data.orphans_purge(do_local_ids=True, do_linked_ids=True, do_recursive=True)


class Worker:
    """Runs jobs (``{"input", "output", "options"}``; options as ``job.run_one`` takes them) in this
    process's Blender. ``status_dir``: where to keep the status file (None: none)."""

    def __init__(self, worker_id, status_dir=None, reset="factory"):
        self.worker_id = worker_id
        self.status_dir = Path(status_dir) if status_dir else None
        self.reset = reset
        self.files = 0
        import bpy  # noqa: F401  (Blender's start-up, paid once per worker, outside any file's seconds)

    def identity(self):
        return worker_identity(self.worker_id)

    def pid(self):
        return os.getpid()

    def _status(self, job):
        if self.status_dir is None:
            return
        self.status_dir.mkdir(parents=True, exist_ok=True)
        path = self.status_dir / "{}.json".format(self.worker_id)
        tmp = path.with_name("." + path.name + ".tmp")
        tmp.write_text(json.dumps(dict(self.identity(), file=job and job["input"], since=time.time(),
                                       files=self.files)))
        os.replace(tmp, path)

    def run(self, job):
        """The record of one file (``job.run_one``'s, or ``{"input", "output", "error"}``), with this
        worker's identity. Never raises for a file's fault."""
        from . import job as one
        t0 = time.perf_counter()
        self._status(job)
        try:
            if self.files:
                reset_blender(self.reset)
            self.files += 1
            args = argparse.Namespace(**job["options"])
            record = one.run_one(Path(job["input"]), Path(job["output"]), args)
        except BatchError as ex:
            record = dict(input=job["input"], output=job["output"], error=str(ex))
        except Exception as ex:  # a defect costs its file, and says where it was
            tb = traceback.extract_tb(ex.__traceback__)[-1]
            record = dict(input=job["input"], output=job["output"], error="unexpected error: {}: {} ({}:{})".format(
                type(ex).__name__, ex, Path(tb.filename).name, tb.lineno))
            print(traceback.format_exc(), file=sys.stderr, flush=True)
        record.setdefault("failure", one.failure(record, job["options"].get("allow_partial", False)))
        record["worker"] = self.identity()
        record["worker_seconds"] = time.perf_counter() - t0
        self._status(None)
        return record


def serve(worker_id, status_dir=None, reset="factory", max_files=0):
    """The local engine's child process: a job per line on stdin, its record per line on stdout."""
    from .cli import claim_stdout
    from .report import json_safe
    # Ctrl-C in a terminal reaches the whole process group; the driver stops the workers itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out = claim_stdout()
    worker = Worker(worker_id, status_dir, reset)
    out.write(json.dumps(dict(ready=worker.identity())) + "\n")
    out.flush()
    for line in sys.stdin:
        if not line.strip():
            continue
        record = worker.run(json.loads(line))
        out.write(json.dumps(json_safe(record), allow_nan=False) + "\n")
        out.flush()
        if max_files and worker.files >= max_files:
            break
    return 0
