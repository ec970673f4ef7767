"""The README's Python example runs as written."""

from __future__ import annotations

import contextlib
import io
import re

import pytest

from conftest import REPO


def test_readme_python_example_runs(monkeypatch):
    pytest.importorskip("shapely")
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## From Python"):]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block, "no python block in the README's 'From Python' section"
    monkeypatch.chdir(REPO)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block.group(1), "README.md", "exec"), {"__name__": "readme"})
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("closed (") and "topology ok: True" in out.getvalue()
    assert lines[-1] == "LineString"
