"""Study: the dispersion curves of Monaghan (2000) Figs. 1–6, paper and full models (default run ≈ 3 s).

``python -m studies.dispersion_figures [--out DIR]`` computes, for each of the paper's
six dispersion figures, ω²(k) on 0 < k ≤ π/Δp with the ``paper`` model (3.12)–(3.15)
as printed and the ``full`` D(k) (both branches, R linearised as the algorithm
computes it), writes one netCDF file per figure, ``fig1.nc`` … ``fig6.nc`` (atomically),
and draws each as ``fig1.png`` … ``fig6.png`` beside it (:mod:`figures.dispersion_figs`;
``--no-figures`` skips the drawing, ``python -m figures.dispersion_figs DIR`` redraws
from the saved files).  One vectorised call per figure: no ``--scheduler``.

Cases (γ = 7, n = 4, h = 1.3Δp, ε = 0.2, ρ̄ = 0.95ρ₀, along x unless varied; square
lattice, cubic spline):

1. reference: ρ̄ = 1.05, ε = 0;       2. n = 2, 4, 6;
3. ρ̄ = 0.95, 1.0, 1.05;              4. ε = 0.10, 0.125, 0.15 at h = 1.5Δp;
5. direction 0°, 30°, 45°;           6. h/Δp = 1.0, 1.25, 1.5.
"""
from __future__ import annotations

import argparse

import numpy as np
import xarray as xr

import dispersion
from dispersion.io import param_attrs

from ._common import add_common_args, cli, fail, output_dir
from ._common import save as save_netcdf

__all__ = ["FIGURES", "BASE", "SMOKE", "compute_figure", "compute", "main"]

#: A tiny run for the smoke test of every study.
SMOKE = ["--nk", "4", "--figures", "5", "--quiet"]

#: Parameters common to all six figures (section 3, "Numerical Results").
BASE = {
    "kernel": "cubic_spline",      # the paper's kernel (section 2)
    "lattice": "square",           # the paper's lattice (section 3)
    "h_over_dp": 1.3,              # h / Δp
    "n": 4.0,                      # artificial-pressure exponent
    "eps": 0.2,                    # artificial-pressure coefficient ε
    "rho_ratio": 0.95,             # ρ̄ / ρ₀
    "gamma": 7.0,                  # Tait exponent
    "direction": 0.0,              # propagation angle from the x axis (rad)
}

#: Per figure: the varied parameter, its values, other overrides, and the paper's caption.
FIGURES = {
    1: ("rho_ratio", [1.05], {"eps": 0.0},
        "Reference dispersion relation, rho/rho0 = 1.05, no artificial pressure"),
    2: ("n", [2.0, 4.0, 6.0], {}, "n = 2, 4, 6; rho/rho0 = 0.95, eps = 0.2"),
    3: ("rho_ratio", [0.95, 1.0, 1.05], {}, "rho/rho0 = 0.95, 1.0, 1.05; n = 4, eps = 0.2"),
    4: ("eps", [0.10, 0.125, 0.15], {"h_over_dp": 1.5},
        "eps = 0.10, 0.125, 0.15; n = 4, rho/rho0 = 0.95, h = 1.5 dp"),
    5: ("direction", list(np.radians([0.0, 30.0, 45.0])), {},
        "direction 0, 30, 45 degrees from x; n = 4, rho/rho0 = 0.95, eps = 0.2"),
    6: ("h_over_dp", [1.0, 1.25, 1.5], {}, "h/dp = 1.0, 1.25, 1.5; n = 4, eps = 0.2, rho/rho0 = 0.95"),
}


def _check_nk(nk):
    if isinstance(nk, bool) or not isinstance(nk, (int, np.integer)) or nk < 2:
        raise ValueError(f"nk must be an integer >= 2, got {nk!r}")
    return int(nk)


def compute_figure(number, *, nk=200) -> xr.Dataset:
    """The curves of one figure as a Dataset (dims ``case``, ``k``, ``branch``).

    Parameters
    ----------
    number : int
        Figure number, 1–6 (see :data:`FIGURES`).
    nk : int
        Number of k points, evenly spaced on (0, π/Δp] (k = π/nk … π).

    Returns
    -------
    xarray.Dataset
        Variables: ``omega2_paper`` (case, k); ``omega2_full_real``/``_imag`` (case, k,
        branch; branch 0 transverse-like, 1 longitudinal-like, by polarisation — the
        largest |X·k̂|², as :func:`dispersion.polarised_omega2`);
        ``c_s`` (case); ``unstable_paper``, ``unstable_full`` (int, 1 where ω² < 0 or
        complex).  The varied parameter is the coordinate of ``case``; every parameter
        is in ``attrs``.

    Examples
    --------
    >>> ds = compute_figure(2, nk=4)
    >>> ds.omega2_full_real.dims, ds.attrs["varied"], ds.case.values.tolist()
    (('case', 'k', 'branch'), 'n', [2.0, 4.0, 6.0])
    """
    if number not in FIGURES:
        raise ValueError(f"figure number must be one of {sorted(FIGURES)}, got {number!r}")
    nk = _check_nk(nk)
    varied, values, over, caption = FIGURES[number]
    k = np.linspace(np.pi / nk, np.pi, nk)
    paper, full, cs = [], [], []
    for v in values:
        p = {**BASE, **over, varied: v}
        common = dict(kernel=p["kernel"], lattice=p["lattice"], h_over_dp=p["h_over_dp"],
                      n=p["n"], eps=p["eps"], rho_ratio=p["rho_ratio"], gamma=p["gamma"],
                      direction=p["direction"])
        wp = dispersion.omega2(k, model="paper", **common)
        wf = dispersion.polarised_omega2(k, local_R=True, **common)      # by polarisation
        paper.append(wp.values)
        full.append(wf.values)
        cs.append(float(wp.c_s))
    paper = np.asarray(paper, float)
    full = np.asarray(full, complex)
    tol = 1e-12
    attrs = param_attrs({name: val for name, val in {**BASE, **over}.items()
                         if name != varied})
    attrs.update(param_attrs({"positive_term": True, "eos": "tait", "local_R_full": True}))
    attrs.update(figure=number, varied=varied, caption=caption, model_paper="paper",
                 model_full="full, local_R=True",
                 unit_system="omega2 in (c0/dp)^2, k in 1/dp, c_s in c0; rho0 = c0 = dp = 1",
                 figure_reference="Monaghan 2000, J. Comput. Phys. 159, Figs. 1-6")
    case_attrs = {"long_name": f"varied parameter: {varied}",
                  "units": "rad" if varied == "direction" else "1"}
    w2 = "(c0/dp)^2"
    return xr.Dataset(
        {
            "omega2_paper": (("case", "k"), paper, {"long_name": "omega^2, paper (3.12)-(3.15)",
                                                     "units": w2}),
            "omega2_full_real": (("case", "k", "branch"), full.real,
                                 {"long_name": "Re omega^2, full D(k)", "units": w2}),
            "omega2_full_imag": (("case", "k", "branch"), full.imag,
                                 {"long_name": "Im omega^2, full D(k)", "units": w2}),
            "c_s": (("case",), np.asarray(cs), {"long_name": "sound speed (3.10)", "units": "c0"}),
            "unstable_paper": (("case", "k"), (paper < 0).astype(np.int8),
                               {"long_name": "1 where the paper model's omega^2 < 0",
                                "units": "1"}),
            "unstable_full": (("case", "k", "branch"),
                              ((full.real < 0) | (np.abs(full.imag) > tol)).astype(np.int8),
                              {"long_name": "1 where the full model's omega^2 < 0 or complex",
                               "units": "1"}),
        },
        coords={"case": ("case", np.asarray(values, float), case_attrs),
                "k": ("k", k, {"units": "1/dp", "long_name": "wavenumber"}),
                "branch": ("branch", np.array([0, 1]),
                           {"long_name": "branch of D(k): 0 transverse-like, 1 "
                                         "longitudinal-like (largest overlap |X.khat|^2 "
                                         "of the eigenvector)",
                            "units": "1"})},
        attrs=attrs,
    )


def compute(*, nk=200, figures=tuple(FIGURES)) -> dict:
    """``{number: Dataset}`` for the requested figures (see :func:`compute_figure`).

    Parameters
    ----------
    nk : int
        Number of k points on (0, π/Δp].
    figures : iterable of int
        Figure numbers.

    Examples
    --------
    >>> sorted(compute(nk=3, figures=(1, 5)))
    [1, 5]
    """
    return {f: compute_figure(f, nk=nk) for f in figures}


def main(argv=None):
    """Command line: compute the six figures' curves, write ``figN.nc`` (and ``figN.png``)
    to ``--out``.

    Returns the list of netCDF files written.

    Examples
    --------
    >>> import tempfile
    >>> [p.name for p in main(["--out", tempfile.mkdtemp(), "--nk", "2", "--figures", "5",
    ...                        "--quiet", "--no-figures"])]
    ['fig5.nc']
    """
    ap = argparse.ArgumentParser(prog="python -m studies.dispersion_figures",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--nk", type=int, default=200, help="k points on (0, pi] (default 200)")
    ap.add_argument("--figures", type=int, nargs="+", default=list(FIGURES),
                    help="figure numbers to compute (default 1 2 3 4 5 6)")
    ap.add_argument("--no-figures", action="store_true", help="write the .nc files only")
    add_common_args(ap, name="dispersion_figures", scheduler=False)
    a = ap.parse_args(argv)
    try:
        _check_nk(a.nk)
        for f in a.figures:
            if f not in FIGURES:
                raise ValueError(f"figure number must be one of {sorted(FIGURES)}, got {f}")
        out = output_dir(a.out)
    except ValueError as exc:
        fail(ap, exc)
    paths = []
    for f in a.figures:
        ds = compute_figure(f, nk=a.nk)
        path = save_netcdf(ds, out / f"fig{f}.nc", source="python -m studies.dispersion_figures",
                           argv=argv, title=f"Monaghan (2000) Fig. {f}: dispersion curves, "
                                            f"{ds.attrs['caption']}")
        paths.append(path)
        if not a.no_figures:
            import matplotlib.pyplot as plt

            from dispersion.io import atomic_savefig
            from figures.dispersion_figs import dispersion_figure
            fig = dispersion_figure(path, expect=f)
            atomic_savefig(fig, out / f"fig{f}.png")
            plt.close(fig)
        if not a.quiet:
            unst_p = ds.unstable_paper.any("k").values.astype(bool)
            unst_f = ds.unstable_full.any("k").values.astype(bool)
            cases = ", ".join(f"{ds.attrs['varied']}={c:.4g}: paper {'UNSTABLE' if up else 'stable'}"
                              f" / full {'UNSTABLE' if uf.any() else 'stable'}"
                              f"{' (' + ','.join('TL'[b] for b in np.flatnonzero(uf)) + ')' if uf.any() else ''}"
                              for c, up, uf in zip(ds.case.values, unst_p, unst_f))
            print(f"fig{f}: {cases}")
    if not a.quiet:
        print(f"wrote {', '.join(p.name for p in paths)}"
              + ("" if a.no_figures else " and the .png of each") + f" in {out}")
    return paths


if __name__ == "__main__":
    cli(main, "python -m studies.dispersion_figures")
