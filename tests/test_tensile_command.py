"""``tensile eps``: its numbers are the engine's, evaluated independently at that ε."""
import json
import subprocess
import sys

import numpy as np
import pytest

import dispersion
from studies._tensile import CFL, main

Q = ["--kernel", "wendland_c2", "--lattice", "square", "--h", "1.3", "--rho", "0.95",
     "--eps", "0.2", "--k-points", "16"]


@pytest.fixture(scope="module")
def res():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["eps", *Q, "--json"]) == 0
    return json.loads(buf.getvalue())


def test_unstable_answer_is_the_engines_mode(res):
    """At ε = 0.2 the square lattice's shear branch grows: the rate equals the largest
    −ω² under the engine's omega2 at the reported wavevector (√(−ω²)), the e-folding time
    is 1/(rate h) in h/c₀ and CFL 0.3 steps are that / 0.3; the stable set matches
    critical_eps run apart."""
    at = res["at_eps"]
    assert at["stable"] is False and at["branch"] == "transverse"
    k, d = at["k"], np.radians(at["direction_deg"])
    w2 = dispersion.omega2([k], kernel="wendland_c2", lattice="square", h_over_dp=1.3, n=4,
                           eps=0.2, rho_ratio=0.95, direction=d, model="full")
    rate = float(np.sqrt(max(0.0, -float(np.min(w2.real)))))
    assert at["growth_rate"] == pytest.approx(rate, rel=1e-6)
    assert at["efold_time"] == pytest.approx(1.0 / (rate * 1.3), rel=1e-6)
    assert at["efold_steps"] == pytest.approx(at["efold_time"] / CFL, rel=1e-12)
    ds = dispersion.critical_eps(kernel="wendland_c2", lattice="square", h_over_dp=1.3, n=4,
                                 rho_ratio=0.95, model="full", eps=0.2, k_points=16)
    assert res["recommended_eps"] == pytest.approx(float(ds.eps_recommended), abs=1e-12)
    assert not np.isfinite(res["eps_crit"]) and res["stable_eps"] == "never stable"
    w0, we = (float(dispersion.omega2([0.01], kernel="wendland_c2", lattice="square",
                                      h_over_dp=1.3, n=4, eps=e, rho_ratio=0.95,
                                      direction=0.0, model="full").real.max())
              for e in (0.0, 0.2))
    assert at["sound_speed_change"] == pytest.approx(np.sqrt(we / w0) - 1, abs=1e-9)


def test_stable_answer_has_no_growing_mode():
    """Hexagonal at ε = 0.2 (inside the stable set): omega2 ≥ 0 on a k sweep along the
    zone's directions at that ε (an independent check of "stable")."""
    import contextlib
    import io

    buf = io.StringIO()
    q = [x if x != "square" else "hexagonal" for x in Q]
    with contextlib.redirect_stdout(buf):
        main(["eps", *q, "--json"])
    a = json.loads(buf.getvalue())
    assert a["at_eps"]["stable"] is True and a["recommended_eps"] < 0.2
    for d in np.linspace(0, np.pi / 6, 4):
        w2 = dispersion.omega2(np.linspace(0.05, 4.0, 40), kernel="wendland_c2",
                               lattice="hexagonal", h_over_dp=1.3, n=4, eps=0.2,
                               rho_ratio=0.95, direction=d, model="full")
        assert float(np.min(w2.real)) > -1e-9


@pytest.mark.parametrize("argv", [["eps", "--h", "0.3"], ["eps", "--lattice", "foo"],
                                  ["eps", "--stress", "0.03", "0"], ["study", "nope"],
                                  ["frobnicate"], ["eps", "--h", "abc"]])
def test_bad_input_one_line_exit_2(argv):
    r = subprocess.run([sys.executable, "-m", "studies._tensile", *argv], capture_output=True,
                       text=True, timeout=300, check=False)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("tensile"), r.stderr


def test_run_speaks_of_the_command_the_user_typed(capsys):
    """`tensile run SCENE --help` shows 'tensile run SCENE' (not python -m simulate), and a
    bad scene is exit 2."""
    with pytest.raises(SystemExit) as exc:
        main(["run", "disk", "--help"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("usage: tensile run disk")
    assert main(["run", "box"]) == 2
