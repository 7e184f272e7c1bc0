"""docs/equations.md names real functions, and code cites the paper in one format.

The map from the paper's equations to the code is only useful while every name in it
exists: import each one.  The citation format "(4.11)" is the one a reader can grep for;
"eq. 4.11", "Eq. (4.11)", "eqs. 3.12–3.15" or "equation 2.2" in code are refused.
"""

import importlib
import pathlib
import re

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
