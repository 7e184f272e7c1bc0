"""The site's docstring hook: a bar of plain text (|k|, an absolute value written for the
terminal) is escaped so that reST does not read a substitution; bars in literals are
left as written.  Checked by rendering with docutils, the parser the site uses."""
import importlib.util
import io
import pathlib

import pytest

docutils_core = pytest.importorskip("docutils.core")

CONF = pathlib.Path(__file__).resolve().parents[1] / "docs" / "conf.py"


def _hook():
    spec = importlib.util.spec_from_file_location("tensile_docs_conf", CONF)
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    return conf._escape_bars


DOC = """Growth rate |Im √ω²| at |k| < π, literal ``|x|`` and role :math:`|k|`.

Example::

    |a| = |b|

>>> abs(-2) == 2  # |x|
True

After the literal block |k| again."""


def _problems(lines):
    """docutils' messages about the text (an undefined substitution is one)."""
    stream = io.StringIO()
    doctree = docutils_core.publish_doctree("\n".join(lines), settings_overrides={
        "report_level": 1, "halt_level": 5, "warning_stream": stream})
    return stream.getvalue(), doctree.astext()


def test_plain_bars_escaped_literals_kept():
    lines = DOC.splitlines()
    raw, _ = _problems(lines)
    assert "substitution" in raw                     # the fault the hook removes
    _hook()(None, "function", "f", None, {}, lines)
    out, text = _problems(lines)
    assert out == ""
    assert "|Im √ω²|" in text and "|k| < π" in text and "|k| again" in text
    assert "``|x|``" in "\n".join(lines) and ":math:`|k|`" in "\n".join(lines)
    assert "    |a| = |b|" in lines and ">>> abs(-2) == 2  # |x|" in lines
