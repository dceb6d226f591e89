"""Helpers of the study tests (tests/test_study*.py): run a study's
short form end to end, and read a study.json document's blocks."""

from __future__ import annotations

import json
from pathlib import Path

from nh_mj.cli import main
from nh_mj.studies.render import render


def block(doc: dict, block_id: str) -> dict:
    """The run block ``block_id`` of a study.json document."""
    return next(b for b in doc["runs"] if b["id"] == block_id)


def short_form(study: Path, tmp_path: Path, capsys) -> tuple[dict, str]:
    """``nh-mj study STUDY --short`` into ``tmp_path``, as CI runs it: it exits 0, every
    block has rows, its page is what its JSON renders to and passes ``--check``. Its
    (study.json document, page)."""
    out = tmp_path / "page"
    code = main(["study", str(study), "--short", "--out", str(out),
                 "--runs", str(tmp_path / "runs")])
    assert code == 0, capsys.readouterr().err
    doc = json.loads((out / "study.json").read_text())
    page = (out / "study.md").read_text()
    assert doc["study"]["short"] is True
    assert all(b["rows"] for b in doc["runs"])
    assert page == render(doc)
    capsys.readouterr()
    assert main(["study", str(study), "--check", str(out)]) == 0, capsys.readouterr().err
    return doc, page
