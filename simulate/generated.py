"""Compiled functions generated from sympy expressions, cached like every other loop.

numba caches a compiled function on disk only when its source is a file; a function
made by :func:`sympy.lambdify` (or ``exec``) has none, and compiling it afresh in every
process costs about a second.  :func:`generated_module` writes a generated source (e.g.
the equation of state's P(ρ) and c²(ρ), printed by sympy from the one expression in
:mod:`dispersion.eos`) to a file named by its digest and imports it, so that its
``@jit`` functions are compiled once and then loaded from numba's cache like the
solver's other loops.  The file goes beside numba's cache of this package
(``simulate/__pycache__/generated``, or ``$NUMBA_CACHE_DIR/generated``), or into the
temporary directory where that is not writable; it is written atomically, so
processes that generate the same source at once do not see a partial file.
"""
from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

import numba

__all__ = ["generated_module", "generated_dir"]


def _writable(d):
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(d, os.W_OK)


@functools.cache
def generated_dir() -> Path:
    """Directory of the generated sources (created on first use)."""
    cache = numba.config.CACHE_DIR
    for d in ((Path(cache) / "generated") if cache else None,
              Path(__file__).resolve().parent / "__pycache__" / "generated",
              Path(tempfile.gettempdir()) / f"simulate-generated-{os.getuid()}"):
        if d is not None and _writable(d):
            return d
    raise OSError("no writable directory for the generated compiled functions")


@functools.cache
def generated_module(stem, source):
    """The module of ``source`` (Python text), written once to ``<stem>_<digest>.py`` in
    :func:`generated_dir` and imported; one module per distinct source and process."""
    digest = hashlib.sha1(source.encode()).hexdigest()[:16]
    name = f"{stem}_{digest}"
    path = generated_dir() / f"{name}.py"
    if not path.exists() or path.read_text() != source:
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(source)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    modname = f"_simulate_generated_{name}"
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    spec.loader.exec_module(module)
    return module
