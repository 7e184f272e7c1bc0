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


def _module_graph(packages, root=ROOT):
    """Module → the modules of ``packages`` it imports (anywhere in its code, relative
    imports resolved); package ``__init__`` files (re-exports) left out."""
    mods = {}
    for pkg in packages:
        for p in (root / pkg).rglob("*.py"):
            if p.name != "__init__.py":
                mods[".".join(p.relative_to(root).with_suffix("").parts)] = p
    graph = {}
    for m, p in mods.items():
        base, deps = m.split(".")[:-1], set()
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ImportFrom):
                b = base[:len(base) - n.level + 1] if n.level else []
                target = ".".join(b + ([n.module] if n.module else []))
                names = [target] + [f"{target}.{a.name}" for a in n.names]
            elif isinstance(n, ast.Import):
                names = [a.name for a in n.names]
            else:
                continue
            deps |= {c for c in names if c in mods and c != m}
        graph[m] = deps
    return graph


def _cycles(graph):
    """Every strongly connected set of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles_inside_the_engine_and_the_solver():
    assert _cycles(_module_graph(("dispersion", "simulate"))) == []


def test_the_cycle_check_sees_a_cycle(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text("def f():\n    from .b import g\n")
    (tmp_path / "pkg" / "b.py").write_text("from . import a\n")
    (tmp_path / "pkg" / "c.py").write_text("from .a import f\n")
    assert _cycles(_module_graph(("pkg",), root=tmp_path)) == [["pkg.a", "pkg.b"]]
