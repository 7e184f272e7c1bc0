"""The ``tensile`` command: the practitioner's question answered in one line of shell.

``tensile eps --kernel wendland_c2 --lattice hexagonal --h 1.3 --rho 0.95 --eps 0.2``
prints which ε keep the lattice stable at every wavevector of the Brillouin zone (the
``full`` model: the SPH equations as integrated), the recommended ε, and at the given ε
either "stable" or the fastest-growing mode — its rate, its e-folding time in h/c₀ and in
time steps at CFL 0.3, its branch, |k| and direction — and the change of the sound speed
(``--json`` for scripts).  ``tensile run SCENE ...`` is ``python -m simulate SCENE ...``,
``tensile study NAME ...`` is ``python -m studies.NAME ...``, ``tensile diagnose FILE``
runs ``studies.diagnose`` where it is installed.  Bad input: one line on stderr, exit 2.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import runpy
import sys

import numpy as np

from dispersion.eos import EOSES
from dispersion.physics import H_MODES, STRESS_RULES

__all__ = ["answer", "words", "main", "CFL"]

#: The Courant number of the time steps counted in the answer (dt = CFL h/c₀).
CFL = 0.3


def _fmt_set(starts, ends, witnessed):
    from figures.maps import fmt_set

    return fmt_set(np.atleast_1d(starts), np.atleast_1d(ends), witnessed=witnessed)


def answer(*, kernel="cubic_spline", lattice="square", h_over_dp=1.3, rho_ratio=0.95, n=4.0,
           eps=0.2, h_mode="fixed", eos="tait", mu=0.0, stress=None, angle=0.0,
           stress_rule=None, k_points=64, refine_iters=20) -> dict:
    """The answer as a dict (what ``tensile eps --json`` prints).

    ``stress``: principal stresses (ρ₀c₀², tension > 0) of a solid with shear modulus
    ``mu``; ρ̄/ρ₀ then follows from :func:`dispersion.stress_state` (``rho_ratio`` is
    ignored) and the EOS is the linear one of (4.7).

    Examples
    --------
    >>> a = answer(kernel="wendland_c2", lattice="hexagonal", h_over_dp=1.3, rho_ratio=0.95,
    ...            k_points=12, refine_iters=6)
    >>> a["at_eps"]["stable"], a["recommended_eps"] < 0.2
    (True, True)
    """
    import dispersion

    opts = dict(kernel=kernel, lattice=lattice, h_over_dp=float(h_over_dp), n=float(n),
                model="full", eps=float(eps), k_points=k_points, refine_iters=refine_iters)
    if h_mode != "fixed":
        opts["h_mode"] = h_mode
    if stress is not None:
        rho, S = dispersion.stress_state(list(stress), np.radians(angle), mu=mu)
        rho_ratio = float(rho[0])
        opts.update(mu=float(mu), stress=S[0], stress_rule=stress_rule or "principal",
                    eos="linear")
    else:
        opts.update(eos=eos)
        if mu:
            opts["mu"] = float(mu)
    opts["rho_ratio"] = float(rho_ratio)
    r = dispersion.critical_eps(**opts)
    h = float(h_over_dp)
    rec = float(r.eps_recommended)
    g = float(r.growth_max)
    at = {"eps": float(eps), "stable": bool(int(r.stable)),
          "sound_speed_change": float(r.sound_speed_change)}
    if not at["stable"]:
        gb = r.growth_max_branch.values
        b = int(np.argmax(gb))
        kv = r.kvec_unstable_branch.values[b]
        efold = 1.0 / (g * h)                                  # [h/c0]: (1/g)[dp/c0] / h
        at.update(growth_rate=g, efold_time=efold, efold_steps=efold / CFL,
                  branch=str(r.branch.values[b]), k=float(np.linalg.norm(kv)),
                  direction_deg=float(np.degrees(r.direction_unstable_branch.values[b])),
                  kvec=[float(v) for v in kv[:dispersion.get_lattice(lattice).dim]])
    L = r.sel(branch="longitudinal")
    return {
        "kernel": kernel, "lattice": lattice, "h_over_dp": h, "rho_ratio": float(rho_ratio),
        "n": float(n), "h_mode": h_mode, "model": "full, R from the local pressure",
        "mu": float(mu), "stress": None if stress is None else [float(s) for s in stress],
        "stable_eps": _fmt_set(r.stable_start.values, r.stable_end.values,
                               r.end_witnessed.values),
        "stable_eps_compressional": _fmt_set(L.stable_start_branch.values,
                                             L.stable_end_branch.values,
                                             L.end_witnessed_branch.values),
        "eps_crit": float(r.eps_crit),
        "recommended_eps": rec if np.isfinite(rec) else None,
        "at_eps": at, "cfl": CFL,
    }


def words(a):
    """The answer in a few lines of text."""
    what = (f"{a['kernel']} kernel, {a['lattice']} lattice, h = {a['h_over_dp']:g} dp, "
            f"rho/rho0 = {a['rho_ratio']:.6g}, n = {a['n']:g}"
            + (f", h_mode {a['h_mode']}" if a["h_mode"] != "fixed" else "")
            + (f", solid mu = {a['mu']:g} under principal stress {a['stress']}"
               if a["stress"] else ""))
    def stable(text):
        return "never (no eps >= 0)" if text == "never stable" else f"for eps in {text}"

    lines = [what + " (full model over the whole Brillouin zone):",
             f"  every branch stable {stable(a['stable_eps'])}",
             f"  compressional branch stable {stable(a['stable_eps_compressional'])}"]
    rec = a["recommended_eps"]
    only = "" if np.isfinite(a["eps_crit"]) else \
        " (stabilises the compressional branch only; the shear branch stays unstable)"
    lines.append(f"  recommended eps: {rec:.4g}{only}" if rec is not None else
                 "  recommended eps: none (no eps >= 0 stabilises the compressional branch)")
    at = a["at_eps"]
    dc = f"sound speed changes by {100 * at['sound_speed_change']:+.2g} % (long waves)"
    if at["stable"]:
        lines.append(f"  at eps = {at['eps']:g}: stable; {dc}")
    else:
        lines.append(f"  at eps = {at['eps']:g}: UNSTABLE: the {at['branch']} branch grows at "
                     f"{at['growth_rate']:.3g} c0/dp, e-folding time {at['efold_time']:.3g} "
                     f"h/c0 = {at['efold_steps']:.3g} time steps at CFL {a['cfl']:g}, at "
                     f"|k| = {at['k']:.3g}/dp, direction {at['direction_deg']:.3g} deg; {dc}")
    from figures.maps import UNWITNESSED, UNWITNESSED_NOTE

    if any(UNWITNESSED in a[k] for k in ("stable_eps", "stable_eps_compressional")):
        lines.append(f"  ({UNWITNESSED_NOTE})")
    return "\n".join(lines)


def _eps_parser():
    p = argparse.ArgumentParser(prog="tensile eps", description="Which artificial-pressure "
                                "ε keeps a lattice stable, and what happens at a given ε.")
    p.add_argument("--kernel", default="cubic_spline", help="kernel (dispersion.KERNELS)")
    p.add_argument("--lattice", default="square",
                   help="square, hexagonal, chain, cubic, bcc, fcc (default square)")
    p.add_argument("--h", "--h-over-dp", dest="h", type=float, default=1.3,
                   help="h/Δp (API: h_over_dp; default 1.3)")
    p.add_argument("--rho", "--rho-ratio", dest="rho", type=float, default=0.95,
                   help="ρ̄/ρ₀ (API: rho_ratio; < 1 is tension; default 0.95)")
    p.add_argument("--n", type=float, default=4.0, help="exponent n of (2.3) (default 4)")
    p.add_argument("--eps", type=float, default=0.2, help="ε to assess (default 0.2)")
    p.add_argument("--h-mode", default="fixed", choices=H_MODES)
    p.add_argument("--eos", default="tait", choices=tuple(EOSES))
    p.add_argument("--mu", type=float, default=0.0, help="shear modulus of a solid (ρ₀c₀²)")
    p.add_argument("--stress", type=float, nargs="+", default=None,
                   help="principal stresses of the solid (ρ₀c₀², tension > 0); sets ρ̄/ρ₀")
    p.add_argument("--angle", type=float, default=0.0,
                   help="angle of the first principal axis from x (degrees)")
    p.add_argument("--stress-rule", default=None, choices=tuple(STRESS_RULES))
    p.add_argument("--k-points", type=int, default=64, help="zone grid levels (default 64)")
    p.add_argument("--json", action="store_true", help="print the answer as JSON")
    return p


def _eps(argv):
    p = _eps_parser()
    a = p.parse_args(argv)
    if a.stress is not None and not a.mu > 0:
        p.error(f"--stress needs a solid: give --mu > 0, got --mu {a.mu:g}")
    try:
        res = answer(kernel=a.kernel, lattice=a.lattice, h_over_dp=a.h, rho_ratio=a.rho,
                     n=a.n, eps=a.eps, h_mode=a.h_mode, eos=a.eos, mu=a.mu, stress=a.stress,
                     angle=a.angle, stress_rule=a.stress_rule, k_points=a.k_points)
    except ValueError as exc:
        p.error(" ".join(str(exc).split()))
    print(json.dumps(res, indent=1) if a.json else words(res))
    return 0


def _forward(module, prog, argv):
    """Run ``python -m module`` with ``argv`` (its own parser, messages and exit codes)."""
    sys.argv = [prog] + list(argv)
    runpy.run_module(module, run_name="__main__", alter_sys=True)
    return 0


def main(argv=None):
    """``tensile {eps,run,study,diagnose} ...`` (``tensile --help``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    usage = ("usage: tensile eps [options] | tensile run SCENE [options] | "
             "tensile study NAME [options] | tensile diagnose FILE")
    if not argv or argv[0] in ("-h", "--help"):
        print(usage + "\n\n" + __doc__.split("\n\n")[1])
        return 0
    cmd, rest = argv[0], argv[1:]
    if cmd == "eps":
        return _eps(rest)
    if cmd == "run":
        from simulate.__main__ import main as run_main
        return run_main(rest, prog="tensile run")
    if cmd == "study":
        import pkgutil

        import studies

        names = sorted(m.name for m in pkgutil.iter_modules(studies.__path__)
                       if not m.name.startswith("_"))
        if not rest or rest[0] not in names:
            got = rest[0] if rest else "nothing"
            print(f"tensile study: error: unknown study {got!r}; choose one of "
                  f"{', '.join(names)}", file=sys.stderr)
            return 2
        return _forward(f"studies.{rest[0]}", f"python -m studies.{rest[0]}", rest[1:])
    if cmd == "diagnose":
        if importlib.util.find_spec("studies.diagnose") is None:
            print("tensile diagnose: error: studies.diagnose is not part of this version",
                  file=sys.stderr)
            return 2
        return _forward("studies.diagnose", "python -m studies.diagnose", rest)
    print(f"tensile: error: unknown command {cmd!r}; {usage}", file=sys.stderr)
    return 2


def entry():
    """The console script: exit with :func:`main`'s code."""
    raise SystemExit(main())


if __name__ == "__main__":
    entry()
