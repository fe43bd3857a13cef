# SPDX-License-Identifier: GPL-3.0-or-later
"""What the command shows: the metrics table or JSON on stdout, and for a library the progress bar and the
summary on stderr."""

import json
import math
import sys
import time
from pathlib import Path


def write_metrics(path, data):
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(json_safe(data), indent=2) + "\n")


def json_safe(obj):
    """Strict JSON: non-finite numbers (e.g. the stretch of a degenerate map) become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def print_table(records, stream):
    cols = ("input", "faces", "islands", "failed", "angle", "area", "l2_stretch", "flipped", "seconds")
    rows = []
    fmt = lambda x: "-" if x is None else ("{:.4g}".format(x) if isinstance(x, float) else str(x))  # noqa: E731
    for r in records:
        # A library's files by their path in it, so two "chair.obj" in two folders stay apart.
        name = r.get("path") or Path(r["input"]).name
        if "error" in r:
            rows.append((name, "-", "-", "-", "-", "-", "-", "-", "error: " + r["error"]))
            continue
        if r.get("skipped"):
            rows.append((name, fmt(r.get("faces")), fmt(r.get("islands")), "-", fmt(r.get("angle")),
                         fmt(r.get("area")), fmt(r.get("l2_stretch")), fmt(r.get("flipped")), "skipped: " + r["skipped"]))
            continue
        rows.append((name, fmt(r["faces"]), fmt(r["islands"]), str(len(r["failed_islands"])),
                     fmt(r["angle"]), fmt(r["area"]), fmt(r["l2_stretch"]), fmt(r["flipped"]),
                     "{:.2f}".format(r["unwrap_seconds"])))
    widths = [max(len(c), *(len(row[i]) for row in rows)) for i, c in enumerate(cols)]
    print("  ".join(c.ljust(w) for c, w in zip(cols, widths)), file=stream)
    for row in rows:
        print("  ".join(v.ljust(w) for v, w in zip(row, widths)), file=stream)
    for r in records:
        name = r.get("path") or Path(r["input"]).name
        for f in r.get("failed_islands", []):
            if f.get("old_uvs_kept", True):
                what = "kept old UVs of {} faces".format(f["faces"])
            elif f["object"] in r.get("uv_map_removed", ()):
                what = "did not unwrap {} faces (no UV map written)".format(f["faces"])
            else:
                what = "did not unwrap {} faces (no old UVs; {} at (0, 0))".format(
                    f["faces"], "written" if r.get("written") else "not written")
            print("  {}: {} on {}: {}".format(name, what, f["object"], f["error"]), file=stream)
        if r.get("written") is False:
            print("  {}: {} not written: {}".format(name, r["output"], r["not_written_because"]), file=stream)
        if r.get("layout_not_written_because"):
            print("  {}: layout not written: {}".format(name, r["layout_not_written_because"]), file=stream)



class Progress:
    """Files done / failed / left and the time to go, on stderr: a tqdm bar on a terminal, otherwise
    (a log, a CI job) one line per file."""

    def __init__(self, total, skipped=0, enabled=True):
        self.total, self.skipped = total, skipped
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self.enabled = enabled
        self.bar = None
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, initial=skipped, unit="file", file=sys.stderr, dynamic_ncols=True,
                                desc="unwrap")
                self.bar.set_postfix_str(self._counts(), refresh=True)

    def _counts(self):
        return "{} done, {} failed{}".format(self.done, self.failed,
                                             ", {} skipped".format(self.skipped) if self.skipped else "")

    def eta(self):
        n = self.done + self.failed
        left = self.total - self.skipped - n
        if not n:
            return None
        return (time.monotonic() - self.t0) / n * left

    def update(self, record):
        if record.get("failure"):
            self.failed += 1
        else:
            self.done += 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix_str(self._counts(), refresh=False)
            self.bar.update(1)
            return
        eta = self.eta()
        print("[{}/{}] {}: {} ({}; ETA {})".format(
            self.skipped + self.done + self.failed, self.total, Path(record["input"]).name,
            "failed" if record.get("failure") else "done", self._counts(),
            "-" if eta is None else duration(eta)), file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def duration(seconds):
    seconds = int(round(seconds))
    if seconds < 60:
        return "{}s".format(seconds)
    if seconds < 3600:
        return "{}m{:02d}s".format(seconds // 60, seconds % 60)
    return "{}h{:02d}m".format(seconds // 3600, seconds % 3600 // 60)


def summary_line(records, workers, engine, seconds, left, stopped_by, manifest):
    """The library run's last line: counts, rate, where the manifest is, and how to resume."""
    done = sum(1 for r in records if not r.get("failure") and not r.get("skipped"))
    failed = sum(1 for r in records if r.get("failure"))
    skipped = sum(1 for r in records if r.get("skipped"))
    ran = done + failed
    parts = ["unwrap.py: {} file{}: {} done, {} failed".format(len(records) + left, "" if len(records) + left == 1
                                                              else "s", done, failed)]
    if skipped:
        parts.append("{} skipped (done before; --force redoes them)".format(skipped))
    if left:
        parts.append("{} not run".format(left))
    rate = " ({:.1f} files/min)".format(60.0 * ran / seconds) if ran and seconds > 0 else ""
    parts.append("{} {} worker{} in {}{}".format(workers, engine, "" if workers == 1 else "s", duration(seconds), rate))
    line = "; ".join(parts) + "; manifest {}".format(manifest)
    if stopped_by:
        line += "\nunwrap.py: stopped by signal {}; run the same command again to resume".format(stopped_by[0])
    return line
