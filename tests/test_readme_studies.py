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

    def started(*a, **k):
        raise _Started
    # every study module's work functions: a command may hand over to another module (an
    # alias to the study it names, a study to its group's module)
    for home in [m for name, m in list(sys.modules.items())
                 if name == "studies" or name.startswith("studies.")]:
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


def test_performance_page_does_not_speak_of_the_issue():
    speed = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    assert "the issue" not in speed.lower()


def test_readme_is_user_documentation():
    """Short (no results tables or timings: those are in docs/results.md and
    docs/performance.md), and every file it points to exists."""
    assert len(README.splitlines()) <= 200
    assert not re.search(r"\d+(\.\d+)? ?s\b.*load", README)
    for path in re.findall(r"`((?:docs/)?[A-Za-z_]+\.md|LICENSE)`", README):
        assert (ROOT / path).exists(), path


@pytest.mark.slow
def test_readme_use_snippet_runs():
    """The Use block, executed as written; the rings run reaches its rebound."""
    block = re.search(r"## Use\n\n```python\n(.*?)```", README, flags=re.S).group(1)
    env = {}
    exec(compile(block, "README.md", "exec"), env)
    assert env["w2"].dims == ("k", "branch")
    assert env["rings"].attrs["rebound_status"] == "reached"
