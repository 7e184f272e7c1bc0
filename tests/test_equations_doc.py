"""docs/equations.md names real functions, the ones that run, and code cites the paper in
one format.

The map from the paper's equations to the code is only useful while every name in it
exists (import each one) and while the function it says computes an equation in a run is
the one that does: small simulations of the scenes run under a profiler, and each
function of the "Computed in the run by" column must have been called.  The citation format "(4.11)" is the one a reader can grep for;
"eq. 4.11", "Eq. (4.11)", "eqs. 3.12–3.15" or "equation 2.2" in code are refused.
"""

import importlib
import pathlib
import re
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "equations.md"
PACKAGES = ("dispersion", "simulate", "studies", "figures", "benchmarks", "tests")
NAME = re.compile(r"`((?:dispersion|simulate|studies|figures)(?:\.[A-Za-z_][A-Za-z0-9_]*)+)`")
#: a citation in another format: "eq."/"eqs."/"Eq." before a number, or a bare number
#: after "equation" ("the continuity equation (3.2)" is the one format, in words)
OTHER_FORMAT = re.compile(r"\b[Ee]qs?\.\s*\(?(?:\d\.\d+|A\d)|\b[Ee]quations?\s+(?:\d\.\d+|A\d)")
#: the paper's numbered equations (sections 2-4 and the appendix)
PAPER = ([f"2.{i}" for i in range(1, 12)] + [f"3.{i}" for i in range(1, 28)]
         + [f"4.{i}" for i in range(1, 15)] + [f"A{i}" for i in range(1, 9)])


def _names():
    return sorted(set(NAME.findall(DOC.read_text())))


def _resolve(dotted):
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
        return obj
    raise ModuleNotFoundError(dotted)


#: small runs that together use every physics family of the solver (fluid with continuity
#: and variable h, grad-h, summation density + XSPH, the elastic solid, a lattice mode)
RUNS = (("expansion_1d", dict(half_length=1.0, t_end=0.1)),
        ("expansion_1d", dict(half_length=1.0, t_end=0.1, h_mode="grad_h", density="summation",
                              dp_follows_h=False)),
        ("rings", dict(dp=0.4, t_end=0.6, stress_rule="principal", xsph=0.0, rotate=30.0)),
        ("disk", dict(grid=10, steps=3, integrator="midpoint", density="summation", xsph=0.5)),
        ("lattice_mode", dict(cells=6, mode="1", periods=0.1, steps_per_period=20)))


def _computed_column():
    """(equation, names) of each paper row's "Computed in the run by" column."""
    lines = DOC.read_text().splitlines()
    head = next(line for line in lines if line.startswith("| Eq. |"))
    col = [c.strip() for c in head.split("|")].index("Computed in the run by")
    return [(line.split("|")[1].strip(), NAME.findall(line.split("|")[col]))
            for line in lines if line.startswith("| (")]


def _code(obj):
    """The code object that runs when ``obj`` computes: a class's own ``__call__`` (a
    term) or ``__init__`` (a source), else the function's."""
    if isinstance(obj, type):
        for name in ("__call__", "__init__"):
            if name in vars(obj):
                return vars(obj)[name].__code__
    return obj.__code__


@pytest.fixture(scope="module")
def called():
    """Code objects of every Python function called during :data:`RUNS`."""
    import simulate
    seen = set()

    def profile(frame, event, arg):
        if event == "call":
            seen.add(frame.f_code)

    for scene, kw in RUNS:
        sys.setprofile(profile)
        try:
            simulate.run(scene, progress=False, **kw)
        finally:
            sys.setprofile(None)
    return seen


def test_every_equation_the_solver_integrates_names_what_computes_it(called):
    rows = _computed_column()
    assert sum(bool(names) for _, names in rows) >= 20
    not_run = [f"{eq}: {n}" for eq, names in rows for n in names
               if _code(_resolve(n)) not in called]
    assert not_run == [], "listed as computing an equation in a run, but never called:\n" \
        + "\n".join(not_run)


def test_the_run_check_can_fail(called):
    """The pair sums outside the pass exist and are correct, but the runs' XSPH is the
    pair pass's: naming ``xsph_velocity`` for (4.14) would be refused."""
    from simulate.terms import pairsums
    assert _code(pairsums.xsph_velocity) not in called
    assert _code(_resolve("simulate.terms.pairpass.pair_pass")) in called


def test_the_table_names_functions():
    assert len(_names()) > 40


@pytest.mark.parametrize("dotted", _names())
def test_every_listed_function_exists(dotted):
    obj = _resolve(dotted)
    assert callable(obj), f"{dotted} in docs/equations.md is not a function or class"


def test_every_equation_of_the_paper_has_a_row():
    rows = [line.split("|")[1].strip() for line in DOC.read_text().splitlines()
            if line.startswith("| (")]
    covered = set()
    for cell in rows:
        tags = re.findall(r"\((\d\.\d+|A\d)\)", cell)
        if len(tags) == 2 and "–" in cell:                    # a range (a)–(b)
            prefix = "A" if tags[0].startswith("A") else tags[0].split(".")[0] + "."
            lo, hi = (int(t.split(".")[-1].lstrip("A")) for t in tags)
            covered |= {f"{prefix}{i}" for i in range(lo, hi + 1)}
        else:
            covered |= set(tags)
    assert sorted(set(PAPER) - covered) == []


def test_one_citation_format_in_code():
    bad = []
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            if f.name == pathlib.Path(__file__).name:
                continue
            for no, line in enumerate(f.read_text().splitlines(), 1):
                if OTHER_FORMAT.search(line):
                    bad.append(f"{f.relative_to(ROOT)}:{no}: {line.strip()}")
    assert bad == [], "cite as (4.11), not:\n" + "\n".join(bad)


def test_the_format_check_can_fail():
    for text in ("eq. (3.16)", "eqs. 3.12–3.15", "Eq. 4.11", "equation 2.2", "eq. A4"):
        assert OTHER_FORMAT.search(text), text
    for text in ("(3.16)", "(3.12)–(3.15)", "(A4)–(A8)", "Monaghan (1992) (2.6)",
                 "the continuity equation (3.2)"):
        assert not OTHER_FORMAT.search(text), text
