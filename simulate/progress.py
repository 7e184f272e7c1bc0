"""A tiny stderr progress bar (no dependency)."""
from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``Progress(total, label)``; call ``update(done, note)``, then ``close()``.

    Redraws at most every 0.2 s; silent when ``enabled`` is False.
    """

    def __init__(self, total, *, label="", enabled=True, stream=None, width=30):
        self.total = max(float(total), 1e-300)
        self.label = label
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.width = width
        self._last = 0.0
        self._t0 = time.perf_counter()

    def update(self, done, note=""):
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.2 and done < self.total:
            return
        self._last = now
        frac = min(max(done / self.total, 0.0), 1.0)
        bar = "#" * int(frac * self.width)
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}% "
                          f"{now - self._t0:6.1f}s {note}")
        self.stream.flush()

    def close(self, note=""):
        if self.enabled:
            self._last = 0.0
            self.update(self.total, note)
            self.stream.write("\n")
            self.stream.flush()
