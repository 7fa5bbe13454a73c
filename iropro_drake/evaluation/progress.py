"""The progress line: runs done, successes, runs per minute, time left (no Drake)."""

from __future__ import annotations

import sys

WIDTH = 24


def progress_line(done: int, total: int, successes: int, seconds: float) -> str:
    per_minute = 60.0 * done / seconds if seconds > 0 and done else 0.0
    left = (total - done) / per_minute * 60.0 if per_minute else None
    filled = int(WIDTH * done / total) if total else WIDTH
    eta = "?" if left is None else f"{int(left // 60)}m{int(left % 60):02d}s"
    return (f"[{'#' * filled}{'.' * (WIDTH - filled)}] {done}/{total} runs, "
            f"{successes} goal seen, {per_minute:.1f} runs/min, {eta} left")


class ProgressBar:
    """Redraws one line on stderr (a terminal) or prints one per run (a log)."""

    def __init__(self, total: int, *, stream=None, enabled: bool = True):
        self.total, self.stream, self.enabled = total, stream or sys.stderr, enabled

    def show(self, done: int, successes: int, seconds: float) -> None:
        if not self.enabled:
            return
        line = progress_line(done, self.total, successes, seconds)
        ending = "\r" if self.stream.isatty() and done < self.total else "\n"
        self.stream.write(line + ending)
        self.stream.flush()
