# SPDX-License-Identifier: GPL-3.0-or-later
"""``OUT/manifest.jsonl``: one JSON record per line, one line per file a library run finished (done or
failed), appended as each file finishes. A rerun reads it back: a file whose content hash and options match
a ``done`` record whose output still exists is skipped, so an interrupted run resumes where it stopped.

Only the driver writes it, one ``os.write`` of a whole line followed by ``fsync``, so a crash leaves every
finished file's line intact and at most a truncated last line, which reading skips (and the next append
starts on a fresh line).
"""

import hashlib
import json
import os
import socket
import time
from pathlib import Path

MANIFEST_NAME = "manifest.jsonl"


def file_hash(path, chunk=1 << 20):
    """``sha256:<hex>`` of the file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while True:
            block = fh.read(chunk)
            if not block:
                break
            h.update(block)
    return "sha256:" + h.hexdigest()


def canonical(options):
    """Options as one comparable string (sorted keys; floats as JSON writes them)."""
    return json.dumps(options, sort_keys=True, separators=(",", ":"))


class Manifest:
    """The manifest of one output folder."""

    def __init__(self, out_dir):
        self.path = Path(out_dir) / MANIFEST_NAME
        self.bad_lines = 0
        self._fd = None

    def read(self):
        """{input path relative to the library: its last record}; lines that are not a JSON object (a
        line cut short by a crash) are skipped and counted in ``bad_lines``."""
        last = {}
        self.bad_lines = 0
        if not self.path.exists():
            return last
        with open(self.path, "rb") as fh:
            for raw in fh:
                try:
                    rec = json.loads(raw)
                except ValueError:
                    self.bad_lines += 1
                    continue
                if isinstance(rec, dict) and isinstance(rec.get("path"), str):
                    last[rec["path"]] = rec
                else:
                    self.bad_lines += 1
        return last

    def open(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        # A line cut short by a crash gets its newline, so the next record starts a line of its own.
        size = os.fstat(self._fd).st_size
        if size:
            with open(self.path, "rb") as fh:
                fh.seek(size - 1)
                if fh.read(1) != b"\n":
                    os.write(self._fd, b"\n")
        return self

    def append(self, record):
        """Write ``record`` as one line and make it durable before returning."""
        line = (json.dumps(record, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")
        written = os.write(self._fd, line)
        while written < len(line):  # a regular file takes it in one go; a full disk raises instead
            written += os.write(self._fd, line[written:])
        os.fsync(self._fd)

    def close(self):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def is_finished(rec, job):
    """Whether ``rec`` (a manifest record) says this very file (same bytes, same seam file) was done with
    the same options, and its output is still there."""
    return (rec is not None and rec.get("status") == "done" and rec.get("sha256") == job["sha256"]
            and rec.get("seam_sha256") == job.get("seam_sha256")
            and canonical(rec.get("options")) == canonical(job["options"]) and Path(job["output"]).is_file())


def manifest_record(job, record, attempts, worker):
    """The manifest line of a finished file: ``record`` is its worker's (``job.run_one``'s, or an error)."""
    failure = record.get("failure")
    metrics = {k: record.get(k) for k in ("angle", "area", "l2_stretch", "flipped", "finite", "faces",
                                          "unwrapped_faces")}
    phases = dict(record.get("phases") or {})
    return dict(
        path=job["path"], output=job["output_rel"], sha256=job["sha256"], seam_file=job.get("seam_file"),
        seam_sha256=job.get("seam_sha256"), options=job["options"],
        status="failed" if failure else "done", reason=failure,
        islands=record.get("islands"), charts=record.get("charts"),
        failed_islands=len(record.get("failed_islands") or []), metrics=metrics,
        seconds=dict(phases, total=record.get("seconds")), unwrap_phases=record.get("unwrap_phases"),
        worker=worker, host=(record.get("worker") or {}).get("host"), pid=(record.get("worker") or {}).get("pid"),
        attempts=attempts, written=record.get("written", False),
        finished=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    )


def worker_identity(worker_id):
    return dict(id=worker_id, host=socket.gethostname(), pid=os.getpid())
