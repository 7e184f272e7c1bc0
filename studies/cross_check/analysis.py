"""Reading a cross-check Dataset: per-model error statistics, the leapfrog's order in dt,
spot-check and unstable-branch verdicts (:func:`summarise`)."""
from __future__ import annotations

import numpy as np

from .cases import PREDICTIONS

__all__ = ["attrs_from_summary", "dt_order", "hmode_summary", "select", "summarise"]


def select(ds, mask):
    """Cases where ``mask`` holds (isel keeps the string dtypes that where() turns to object)."""
    return ds.isel(case=np.flatnonzero(np.asarray(mask)))


def dt_order(ds):
    """Order p of the leapfrog's error in ω² from the ``dt`` group, per series.

    Two estimates: the slope of log|ω²_measured − ω²_full_local| against log dt (uses the
    model), and a model-free one, log₂ of the ratio of successive differences of
    ω²_measured at halved dt.  Also the spread of the phase-corrected ω²_dt0.

    Returns a list of dicts (one per series).
    """
    sel = select(ds, ds.group == "dt")
    out = []
    if sel.sizes.get("case", 0) == 0:
        return out
    for mode in np.unique(sel["mode"].values):
        s = select(sel, sel["mode"] == mode).sortby("dt")
        dt = s.dt.values
        w = s.omega2_measured.values
        err = np.abs(w - s.omega2_full_local.values)
        slope = float(np.polyfit(np.log(dt), np.log(err), 1)[0])
        dif = np.abs(np.diff(w))
        free = np.log(dif[1:] / dif[:-1]) / np.log(dt[2:] / dt[1:-1]) if dif.size > 1 else []
        out.append({"mode": str(mode), "branch": str(s.branch.values[0]),
                    "omega2_full_local": float(s.omega2_full_local.values[0]),
                    "order_fit": slope, "order_model_free": [float(v) for v in free],
                    "rel_err": (err / np.abs(s.omega2_full_local.values)).tolist(),
                    "steps_per_period": s.steps_per_period.values.astype(int).tolist(),
                    "dt0_spread_rel": float(np.ptp(s.omega2_measured_dt0.values)
                                            / abs(s.omega2_full_local.values[0]))})
    return out


def hmode_summary(ds):
    """The ``hmode`` group per variant (h_mode, density, dp_follows_h): cases, matches of
    ``full_local`` and its largest relative error (|ω²| ≥ 0.01), before and after the
    leapfrog's phase error is removed (``omega2_measured_dt0``).

    Returns a list of dicts (one per variant, in the order met).
    """
    sel = select(ds, (ds.group == "hmode") & (ds.status == "ok"))
    out = []
    if sel.sizes.get("case", 0) == 0:
        return out
    keys = list(zip(sel.h_mode.values.tolist(), sel.density.values.tolist(),
                    sel.dp_follows_h.values.astype(int).tolist()))
    for key in dict.fromkeys(keys):
        idx = [i for i, k in enumerate(keys) if k == key]
        s = sel.isel(case=idx)
        meas, pred = s.omega2_measured.values, s.omega2_full_local.values
        big = np.abs(meas) >= 0.01
        rel = np.abs(pred - meas) / np.abs(meas)
        rel0 = np.abs(pred - s.omega2_measured_dt0.values) / np.abs(meas)
        out.append({"h_mode": key[0], "density": key[1], "dp_follows_h": key[2],
                    "cases": len(idx), "match": int(s.match_full_local.values.sum()),
                    "lattices": ",".join(dict.fromkeys(s.lattice.values.tolist())),
                    "growing": int((meas < 0).sum()),
                    "max_rel": float(rel[big].max()) if big.any() else float("nan"),
                    "max_rel_dt0": float(rel0[big].max()) if big.any() else float("nan"),
                    "max_abs_small": float(np.abs(pred - meas)[~big].max())
                    if (~big).any() else float("nan")})
    return out


def summarise(ds):
    """Per-model error statistics, dt order, spot-check and unstable-branch verdicts.

    Returns a dict (also what :func:`main` prints and stores in attrs).
    """
    out = {"models": {}}
    tab_all = select(ds, ds.group == "table")
    tab = select(tab_all, tab_all.status == "ok")
    out["null_modes"] = [
        {k: (str(tab_all[k].values[i]) if tab_all[k].dtype.kind in "US" else
             float(tab_all[k].values[i]))
         for k in ("kernel", "lattice", "h_over_dp", "eps", "rho_ratio", "mode", "branch",
                   "omega2_planned")}
        for i in np.flatnonzero(tab_all.status.values != "ok")]
    if tab.sizes.get("case", 0):
        for m in PREDICTIONS:
            ap = tab[f"applies_{m}"].astype(bool).values
            rel = np.abs(tab[f"rel_diff_{m}"].values[ap])
            ab = np.abs(tab[f"abs_diff_{m}"].values[ap])
            big = np.abs(tab.omega2_measured.values[ap]) >= 0.01
            paper = ap & (tab.kernel.values == "cubic_spline") & np.isclose(
                tab.h_over_dp.values, 1.3) & np.isclose(tab.eps.values, 0.2) & np.isclose(
                tab.rho_ratio.values, 0.95) & (tab.lattice.values == "square")
            out["models"][m] = {
                "cases": int(ap.sum()), "match": int(tab[f"match_{m}"].values[ap].sum()),
                "max_rel": float(rel[big].max()) if big.any() else float("nan"),
                "median_rel": float(np.median(rel[big])) if big.any() else float("nan"),
                "max_abs_small": float(ab[~big].max()) if (~big).any() else float("nan"),
                "max_abs_dt0": float(np.abs(tab[f"abs_diff_dt0_{m}"].values[ap]).max()),
                "paper_point_max_rel": float(np.abs(tab[f"rel_diff_{m}"].values[paper]).max())
                if paper.any() else float("nan")}
        out["describes"] = [m for m, v in out["models"].items()
                            if v["match"] == v["cases"] and v["cases"] == tab.sizes["case"]]
    out["dt_order"] = dt_order(ds)
    out["hmode"] = hmode_summary(ds)
    spot = select(ds, ds.group == "spot")
    out["spot"] = []
    for i in range(spot.sizes.get("case", 0)):
        s = spot.isel(case=i)
        grows = bool(s.omega2_measured < 0 and s.growth_factor > 1.5)
        steady = bool(s.omega2_measured > 0 and s.growth_factor < 1 + 1e-3)
        out["spot"].append({
            "kernel": str(s.kernel.values), "h_over_dp": float(s.h_over_dp),
            "side": str(s.side.values), "eps": float(s.eps),
            "eps_crit_map": float(s.eps_crit_map), "eps_crit_k": float(s.eps_crit_k),
            "k_star": float(s.k_star), "k": float(s.k), "cells": int(s.cells),
            "mode": str(s["mode"].values), "omega2_measured": float(s.omega2_measured),
            "omega2_full_local": float(s.omega2_full_local),
            "growth_factor": float(s.growth_factor), "duration": float(s.duration),
            "ok": grows if str(s.side.values) == "below" else steady})
    un = select(ds, ds.group == "unstable")
    out["unstable"] = []
    for i in range(un.sizes.get("case", 0)):
        s = un.isel(case=i)
        g_meas = float(np.sqrt(max(-float(s.omega2_measured), 0.0)))
        g_pred = float(np.sqrt(max(-float(s.omega2_full_local), 0.0)))
        out["unstable"].append({"eps": float(s.eps), "mode": str(s["mode"].values),
                                "branch": str(s.branch.values), "growth_measured": g_meas,
                                "growth_full_local": g_pred,
                                "growth_map": float(s.growth_map),
                                "rel_err": abs(g_meas / g_pred - 1) if g_pred else np.inf})
    return out


def attrs_from_summary(summ):
    """The summary as netCDF-safe global attributes ``summary_*``."""
    a = {}
    for m, v in summ.get("models", {}).items():
        for k, x in v.items():
            a[f"summary_{m}_{k}"] = x
    a["summary_describes"] = ",".join(summ.get("describes", []))
    for d in summ["dt_order"]:
        a[f"summary_dt_order_{d['branch']}"] = d["order_fit"]
    for h in summ.get("hmode", []):
        tag = f"{h['h_mode']}_{h['density']}_dp{'follows' if h['dp_follows_h'] else 'fixed'}"
        a[f"summary_hmode_{tag}_match"] = f"{h['match']}/{h['cases']}"
        a[f"summary_hmode_{tag}_max_rel"] = h["max_rel"]
    a["summary_spot_ok"] = int(all(s["ok"] for s in summ["spot"])) if summ["spot"] else -1
    return a
