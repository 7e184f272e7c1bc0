"""The README and the studies' command lines agree: every ``python -m studies.NAME …``
the README shows runs as written (up to the start of the work), the ``--scheduler``
column is what each study's ``--help`` offers, and the studies, figures, docs and README
cite no design file the repository does not have."""
import importlib
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
COMMANDS = sorted(set(c.strip() for c in re.findall(r"(python -m studies\.[a-z_]+[^`\n|]*)", README)))


#: The functions that start a study's work (as in tests/test_studies_smoke.py).
WORK = ("compute", "compute_chunks", "compute_figure", "case_table", "quick_table",
        "spot_cases", "dt_cases", "unstable_cases", "jobs", "paper_table")


class _Started(Exception):
    """Raised by the patched work functions: the command got past its checks."""


def _run_until_work(argv_line, monkeypatch, tmp_path):
    parts = argv_line.split()
    mod = importlib.import_module(parts[2])
    home = sys.modules[mod.main.__module__]

    def started(*a, **k):
        raise _Started
    for w in WORK:
        if hasattr(home, w):
            monkeypatch.setattr(home, w, started)
    monkeypatch.chdir(tmp_path)                  # the default --out goes under tmp_path
    with pytest.raises(_Started):
        mod.main(parts[3:])


def test_readme_shows_study_commands():
    names = {c.split()[2] for c in COMMANDS}
    assert {"studies.critical_eps", "studies.paper_scenes", "studies.cross_check"} <= names


@pytest.mark.parametrize("command", COMMANDS)
def test_readme_command_runs_as_written(command, monkeypatch, tmp_path):
    if "NAME" in command:
        pytest.skip("the generic form")
    _run_until_work(command, monkeypatch, tmp_path)


def test_scheduler_column_matches_help(capsys):
    rows = re.findall(r"^\| `([a-z_]+)` \|.*\| (yes|no) \|$", README, flags=re.M)
    assert len(rows) >= 6
    for name, claim in rows:
        with pytest.raises(SystemExit):
            importlib.import_module(f"studies.{name}").main(["--help"])
        assert ("--scheduler" in capsys.readouterr().out) == (claim == "yes"), name


def test_no_citation_of_a_missing_design_file():
    assert not (ROOT / "DESIGN.md").exists()
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for pkg in ("studies", "figures", "dispersion", "simulate", "benchmarks", "tests"):
        files += [p for p in sorted((ROOT / pkg).rglob("*.py")) if p.name != Path(__file__).name]
    hits = [str(p.relative_to(ROOT)) for p in files if "DESIGN.md" in p.read_text("utf-8")]
    assert hits == []


def test_speed_section_does_not_speak_of_the_issue():
    speed = README[README.index("## Speed"):README.index("## Studies")]
    assert "the issue" not in speed.lower()
