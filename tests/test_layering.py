"""The package layers, read from the source with ``ast`` (doctest examples included):
``dispersion`` imports neither ``simulate``, ``studies`` nor ``figures``; ``figures`` reads
saved data with dispersion/xarray/matplotlib and imports neither ``studies`` nor
``simulate``."""
import ast
import doctest
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {"dispersion": {"simulate", "studies", "figures"},
             "figures": {"simulate", "studies"}}


def _imported(tree, package, module_path):
    """Top-level package names a syntax tree imports (relative imports resolved)."""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:                                   # relative: inside `package`
                names.add(package)
            elif node.module:
                names.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call):                     # importlib.import_module("x")
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in ("import_module", "__import__") and node.args and isinstance(
                    node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                names.add(node.args[0].value.split(".")[0])
    return names


def _doctest_sources(tree):
    """The source of every doctest example in the module's docstrings."""
    parser = doctest.DocTestParser()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                for ex in parser.get_examples(doc):
                    yield ex.source


def _violations(package, root=ROOT):
    out = []
    for path in sorted((root / package).rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        trees = [("code", tree)]
        for src in _doctest_sources(tree):
            try:
                trees.append(("doctest", ast.parse(src)))
            except SyntaxError:             # a continuation fragment; parsed with its start
                continue
        for where, t in trees:
            bad = _imported(t, package, path) & FORBIDDEN[package]
            out += [f"{path.relative_to(root)} ({where}) imports {b}" for b in sorted(bad)]
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_layers(package):
    assert _violations(package) == []


def test_the_check_sees_code_and_doctests(tmp_path):
    """A planted import in code and one in a doctest are both reported."""
    pkg = tmp_path / "figures"
    pkg.mkdir()
    (pkg / "a.py").write_text('"""\n>>> from studies import limits\n"""\nimport numpy\n')
    (pkg / "b.py").write_text("from simulate.api import run\nfrom . import a\n")
    assert _violations("figures", tmp_path) == ["figures/a.py (doctest) imports studies", "figures/b.py (code) imports simulate"]
