"""docs/performance.md is what ``python -m benchmarks.report`` makes from the committed
results files: a number typed into the page by hand, or a results file changed without
regenerating the page, fails here."""
import json
import pathlib
import shutil

import pytest

from benchmarks import report

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
PAGE = ROOT / "docs" / "performance.md"


def test_committed_page_is_the_generated_page():
    assert PAGE.read_text(encoding="utf-8") == report.render(str(RESULTS)), (
        "docs/performance.md differs from the results files: run python -m benchmarks.report")


def test_every_results_file_has_its_section_and_command():
    page = report.render(str(RESULTS))
    for f in sorted(RESULTS.glob("*.json")):
        assert f"File: `benchmarks/results/{f.name}`" in page, f.name
    sections = page.split("\n## ")[1:-1]            # the last one: not measured
    assert len(sections) == len(list(RESULTS.glob("*.json")))
    assert all("Command: `python -m benchmarks." in s for s in sections)


def _copy(tmp_path):
    d = tmp_path / "results"
    shutil.copytree(RESULTS, d)
    return d


def test_a_changed_number_changes_the_page_and_check_fails(tmp_path, capsys):
    d = _copy(tmp_path)
    f = d / "tank.json"
    data = json.loads(f.read_text())
    before = report.render(str(d))
    data["rows"][0]["best_wall"] = 12.3456
    f.write_text(json.dumps(data))
    after = report.render(str(d))
    assert after != before and "| 12.35 |" in after and "| 12.35 |" not in before
    page = tmp_path / "performance.md"
    page.write_text(before)
    with pytest.raises(SystemExit) as e:
        report.main(["--results", str(d), "--out", str(page), "--check"])
    assert e.value.code == 1
    report.main(["--results", str(d), "--out", str(page)])
    assert page.read_text() == after
    report.main(["--results", str(d), "--out", str(page), "--check"])
    assert "up to date" in capsys.readouterr().out


def test_unknown_results_file_is_refused_by_name(tmp_path, capsys):
    d = _copy(tmp_path)
    (d / "mystery.json").write_text("{}")
    with pytest.raises(SystemExit) as e:
        report.main(["--results", str(d), "--out", str(tmp_path / "p.md")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mystery.json" in err[0]
    assert not (tmp_path / "p.md").exists()
