"""A small stderr progress bar for long runs: quiet unless stderr is a terminal.

Kept instead of tqdm (not a dependency; the solver needs only a bar, elapsed time and an
estimate of the time left, and tqdm's ``disable=None`` terminal test is the one line
here), so no package is added for it.
"""
from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


def _isatty(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """``Progress(total, label)``; call ``update(done, note)``, then ``close()``.

    Redraws at most every 0.2 s, showing the fraction done, the elapsed time and the
    estimated time left; silent when ``enabled`` is False or (unless ``force``) when the
    stream is not a terminal — a log file or CI output gets no carriage-return lines.

    Examples
    --------
    >>> import io
    >>> p = Progress(10, stream=io.StringIO())     # not a terminal: quiet
    >>> p.enabled
    False
    >>> s = io.StringIO()
    >>> p = Progress(10, label="run", stream=s, force=True)
    >>> p.update(10); p.close()
    >>> "100.0%" in s.getvalue()
    True
    """

    def __init__(self, total, *, label="", enabled=True, stream=None, width=30, force=False):
        self.total = max(float(total), 1e-300)
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = bool(enabled) and (force or _isatty(self.stream))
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
        spent = now - self._t0
        left = spent * (1 - frac) / frac if frac > 0 else float("nan")
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {100 * frac:5.1f}% "
                          f"{spent:6.1f}s (~{left:.0f}s left) {note}")
        self.stream.flush()

    def close(self, note=""):
        if self.enabled:
            self._last = 0.0
            self.update(self.total, note)
            self.stream.write("\n")
            self.stream.flush()
