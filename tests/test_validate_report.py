"""docs/validation.md is rendered whole from docs/validation.json (sphcast.verify.validate_report):
the committed page is exactly what the shipped json renders to, and rendering is
deterministic. Runs no simulation.

After a change to the json or the renderer: ``sphcast validate --report``.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

from sphcast.verify import validate_report

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def shipped() -> dict:
    return json.loads((DOCS / "validation.json").read_text())


def test_render_is_deterministic_and_leaves_the_json_alone():
    res = shipped()
    before = copy.deepcopy(res)
    first = validate_report.render(res)
    assert validate_report.render(res) == first
    assert res == before


def test_committed_page_is_the_render_of_the_shipped_json():
    page = (DOCS / "validation.md").read_text()
    assert validate_report.render(shipped()) == page, (
        "docs/validation.md differs from its render: run sphcast validate --report")


def test_every_case_and_its_command_are_on_the_page():
    res = shipped()
    page = validate_report.render(res)
    for key, name in validate_report.CASES.items():
        if res.get(key):
            assert f"| {name} |" in page
            cmd, date = validate_report._made_by(res, key)
            assert cmd and date and f"`{cmd}`" in page
    # the refine block stays where sphcast.verify.refine --write looks for it
    assert page.count(validate_report.REFINE_START) == page.count(validate_report.REFINE_END) == 1


def test_numbers_come_from_the_json():
    """A changed value in the json changes the page (the text is not fixed)."""
    res = shipped()
    base = validate_report.render(res)
    res["dambreak_refine"][-1]["best_mean_rel_err"] = 0.1234
    res["hydrostatic"][0]["rms_p"] = 0.5678
    page = validate_report.render(res)
    assert "12.34 %" in page and "12.34 %" not in base
    assert "0.5678" in page and "0.5678" not in base


def test_report_flag_rewrites_the_page_without_running(tmp_path):
    (tmp_path / "validation.json").write_text((DOCS / "validation.json").read_text())
    p = subprocess.run([sys.executable, "-m", "sphcast", "validate", "--report", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-1500:]
    assert (tmp_path / "validation.md").read_text() == (DOCS / "validation.md").read_text()
    assert not (tmp_path / "figures").exists()      # nothing ran
