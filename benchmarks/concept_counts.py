"""How often the physics options are re-declared: files and lines per concept, definitions
of each choice set, functions over 100 lines (the before/after table of docs/design.md).

    python benchmarks/concept_counts.py [TREE]        # default: this checkout

Counts the ``.py`` files of dispersion, simulate, studies and figures, like ``grep -rlw
NAME`` (files) and ``grep -rw NAME`` (lines).  A second or so.
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

PACKAGES = ("dispersion", "simulate", "studies", "figures")
CONCEPTS = ("h_mode", "stress_rule", "density", "local_R", "dp_follows_h", "trace_factor",
            "switch_slope", "positive_term")
CHOICE_SETS = ("H_MODES", "DENSITIES", "STRESS_RULES", "MODELS", "EOSES", "KERNELS")


def _files(root):
    return sorted(p for pkg in PACKAGES for p in (root / pkg).rglob("*.py"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree", nargs="?", default=".", help="checkout to count (default: .)")
    root = Path(ap.parse_args(argv).tree)
    if not all((root / pkg).is_dir() for pkg in PACKAGES):
        print(f"concept_counts: {str(root)!r} is not a Tensile checkout", file=sys.stderr)
        return 2
    texts = {p: p.read_text(encoding="utf-8") for p in _files(root)}
    for name in CONCEPTS:
        word = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])")
        lines = {p: sum(1 for ln in t.splitlines() if word.search(ln)) for p, t in texts.items()}
        print(f"{name:15s} files {sum(1 for v in lines.values() if v):3d}  "
              f"lines {sum(lines.values()):4d}")
    for name in CHOICE_SETS:
        d = re.compile(rf"^\s*{name}\s*(:[^=]*)?=", re.M)
        where = [str(p.relative_to(root)) for p, t in texts.items() if d.search(t)]
        print(f"{name:15s} defined {len(where)}x  {' '.join(where)}")
    long = []
    for p, t in texts.items():
        for n in ast.walk(ast.parse(t)):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                size = n.end_lineno - n.lineno + 1
                if size > 100:
                    long.append((size, f"{p.relative_to(root)}:{n.name}"))
    print(f"functions over 100 lines: {len(long)}")
    for size, where in sorted(long, reverse=True):
        print(f"  {size:4d} {where}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
