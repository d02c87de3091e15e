"""The certify summary text: a fragile rank on one line, the proven distance bracket."""

from __future__ import annotations

from pathlib import Path

import obscert
import obscert.certify.pipeline
from obscert.problems import load_problem

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "problems" / "paper"


FRAGILE = """
[problem]
name = "fragile-rank"
source = "tests: hand-built, a coupling 1.5 x the rank threshold"
[system]
A = [[-1.0, 1.5e-9], [1.5e-9, -0.5]]
C = [[1.0, 0.0]]
"""


def test_certify_text_names_a_fragile_rank_on_one_line(cli, tmp_path: Path) -> None:
    path = tmp_path / "fragile.toml"
    path.write_text(FRAGILE, encoding="utf-8")
    code, out, _ = cli("certify", str(path))
    assert code == 0
    lines = [ln for ln in out.splitlines() if ln.startswith("fragile rank:")]
    assert len(lines) == 1 and "neighbouring decision gives rank 1" in lines[0]
    calm = tmp_path / "calm.toml"
    calm.write_text(FRAGILE.replace("1.5e-9", "1e-3"), encoding="utf-8")
    code, out, _ = cli("certify", str(calm))
    assert code == 0 and "neighbouring decision" not in out


# --------------------------------------------------------------------------- distance bracket
def test_certify_text_shows_the_bracket_and_data_rtol_overrides(cli) -> None:
    from obscert.tolerances import fmt_bracket

    path = PAPER / "c4-spatial-manoeuvre.toml"
    code, out, _ = cli("certify", str(path))
    assert code == 0 and "verdict:      detectable" in out
    cert = obscert.certify_detectability(load_problem(path).system)
    d = cert.distance
    line = (f"distance to non-detectability: {fmt_bracket(d.lower, d.upper)} "
            "relative (data precision 1e-09)")
    assert line in out.splitlines()
    # the printed data carry 1-3 digits: at data_rtol 1e-3 the model is within the data's
    # precision of a non-detectable one
    code, out, _ = cli("certify", str(path), "--data-rtol", "1e-3")
    assert code == 1 and "verdict:      not_detectable" in out
    assert "relative (data precision 0.001)" in out


SCALED = """
[problem]
name = "scaled-rank"
source = "tests: hand-built, modes at -1000 and -500 along the diagonals, the second unseen"
[system]
A = [[-750.0, -250.0], [-250.0, -750.0]]
C = [[1.0, 1.0]]
"""


def test_rank_text_shows_the_evidence_relative_to_its_scale_once(cli, tmp_path: Path) -> None:
    # the rank evidence holds values relative to max(||A||, ||C||) = 1000 here; the text
    # shows them as they are, not divided by the scale a second time
    path = tmp_path / "scaled.toml"
    path.write_text(SCALED, encoding="utf-8")
    _, verbose, _ = cli("certify", str(path), "-v")
    ev = obscert.observability(load_problem(path).system).rank_evidence
    assert 0.1 < ev.smallest_kept <= 1.0
    line = next(ln for ln in verbose.splitlines() if ln.startswith("rank:"))
    assert f"smallest kept {ev.smallest_kept:.2g}" in line or f"gap {ev.gap:.2g}" in line
