"""Command line: ``python -m simulate SCENE [--param value ...] [--out FILE.nc]``.

The options of each scene are the fields of its ``Params`` (``--t-end``,
``--eps`` …); ``python -m simulate SCENE --help`` lists them with units and
defaults.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys

from .api import run
from .scenes import SCENES, get_scene
from .solver import RunInterrupted, SimulationError


def _bool(s):
    v = str(s).strip().lower()
    if v in ("1", "true", "yes", "on"):
        return True
    if v in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected a boolean (true/false), got {s!r}")


def build_parser(scene, prog="python -m simulate"):
    mod = get_scene(scene)
    p = argparse.ArgumentParser(prog=f"{prog} {scene}",
                                description=(mod.__doc__ or "").strip().splitlines()[0])
    for f in dataclasses.fields(mod.Params):
        typ = f.metadata.get("type") or {bool: _bool, int: int, float: float}.get(
            type(f.default), str)
        typ = _bool if typ is bool else typ             # "false" is False, not True
        p.add_argument("--" + f.name.replace("_", "-"), dest=f.name, type=typ, default=f.default,
                       help=f"{f.metadata.get('help', '')} (default: {f.default!r})")
    p.add_argument("--out", default=None,
                   help="netCDF output file (without it the run is not saved): written "
                        "atomically, missing parent folders are "
                        "created, and a path that cannot be written is an error before the "
                        "run; a run stopped by a NaN, a CFL violation or Ctrl-C/SIGTERM "
                        "saves its last good state there")
    p.add_argument("--vtk", action="store_true",
                   help="also write the snapshots for ParaView beside --out: NAME.pvd (the "
                        "time series index) and NAME_vtk/NAME_NNNN.vtu (needs meshio: pip "
                        "install 'tensile[vtk]')")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--threads", type=int, default=None,
                   help="threads of the compiled pair loops (default: the cores other "
                        "processes leave free)")
    return p


def main(argv=None, *, prog="python -m simulate"):
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(f"usage: {prog} SCENE [options] [--out FILE.nc]\nscenes: {', '.join(SCENES)}"
              f"\n({prog} SCENE --help lists a scene's parameters)")
        return 0
    scene = argv[0]
    if scene not in SCENES:
        print(f"error: unknown scene {scene!r}; choose one of {SCENES}", file=sys.stderr)
        return 2
    ns = build_parser(scene, prog).parse_args(argv[1:])
    args = vars(ns)
    out, quiet, nthreads = args.pop("out"), args.pop("quiet"), args.pop("threads")
    vtk = args.pop("vtk")
    try:
        ds = run(scene, out=out, progress=not quiet, threads=nthreads, vtk=vtk, **args)
    except RunInterrupted as err:
        print(f"{err}" + (f" (last good state saved to {out})" if out else ""),
              file=sys.stderr)
        return 143 if err.signal == "SIGTERM" else 130
    except SimulationError as err:
        print(f"stopped: {err}" + (f" (last good state saved to {out})" if out else ""),
              file=sys.stderr)
        return 1
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted before the time loop or while writing: nothing saved",
              file=sys.stderr)
        return 130
    print(f"{scene}: {ds.attrs.get('steps_done')} steps, status {ds.attrs.get('status')}"
          + (f", saved {out}" if out else ", not saved (no --out given)")
          + (" (+ .pvd/.vtu)" if vtk else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
