"""Reports: the paper reproduction from the bundled problem files, small reports, bad input."""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

import obscert as oc
from obscert.cli import EXIT_CODES, run
from obscert.errors import ProblemFileError
from obscert.problems import load_problem, parse_problem
from obscert.report.claims import claim_id, reference
from obscert.report.text import command_line, compress_names, fmt_eig, fmt_eigs, md_table
from obscert.report.writer import (
    COLUMNS,
    PAPER_CLAIMS,
    REPORT_FORMAT,
    ReportResult,
    build_report,
    write_reports,
)

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "problems" / "paper"
PAPER_FILES = sorted(PAPER.glob("*.toml"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

EXPLICIT = """\
[problem]
name = "tiny-explicit"
source = "test: double integrator and a hidden stable state"

[system]
A = [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -2.0]]
C = [[1.0, 0.0, 0.0]]
state_names = ["p", "v", "h"]

[expect]
rank = 2
verdict = "detectable"
unobservable_states = ["h"]
"""


class _Paper:
    """The full paper report, built once for the module."""

    def __init__(self, result: ReportResult, out: Path) -> None:
        self.result, self.out = result, out
        self.md = (out / "paper-reproduction.md").read_text(encoding="utf-8")
        self.doc = json.loads((out / "paper-reproduction.json").read_text(encoding="utf-8"))
        self.rows = {r["problem"]: r for r in self.doc["rows"]}


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> Iterator[_Paper]:
    out = tmp_path_factory.mktemp("paper-report")
    calls: list[tuple[int, int, str]] = []
    old = os.getcwd()
    os.chdir(ROOT)
    try:
        result = build_report([PAPER], out, progress=lambda *a: calls.append(a))
    finally:
        os.chdir(old)
    report = _Paper(result, out)
    report.calls = calls  # type: ignore[attr-defined]
    yield report


def _claim_of(path: Path) -> str:
    """The claim a bundled file reproduces, read from the file itself: "claim Cn" in the
    source, else "first/second/third case" (section 4) in the claim, else the file name."""
    problem = load_problem(path)
    m = re.search(r"\bclaim (C\d)\b", problem.source)
    if m:
        return m.group(1)
    m = re.search(r"\b(first|second|third) case\b", problem.expect.paper_claim)
    if m:
        return {"first": "C4", "second": "C5", "third": "C6"}[m.group(1)]
    m = re.match(r"c(\d)-", path.name)
    assert m is not None, path
    return f"C{m.group(1)}"


def _table(md: str, heading: str) -> list[list[str]]:
    """The body rows of the first Markdown table after ``heading`` (cells stripped)."""
    lines = md.split("\n")
    start = lines.index(heading)
    rows: list[list[str]] = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            rows.append([c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]])
        elif rows:
            break
    assert len(rows) >= 2, f"no table under {heading!r}"
    return rows[2:] if set(rows[1][0]) <= {"-"} else rows[1:]


def _rank(path: Path) -> int:
    problem = load_problem(path)
    return oc.observability(problem.system, problem.tolerances).rank


# --------------------------------------------------------------------------- full paper report
@pytest.mark.slow
def test_paper_report_names_every_claim_and_every_problem_file(paper: _Paper) -> None:
    for cid, (case, _) in PAPER_CLAIMS.items():
        assert f"### {cid}: {case}" in paper.md
    assert [r[0] for r in _table(paper.md, "## Claims at a glance")] == list(PAPER_CLAIMS)
    for path in PAPER_FILES:
        name = load_problem(path).name
        assert f"\n#### {name}\n" in paper.md
        assert f"File `problems/paper/{path.name}`" in paper.md
    assert sorted(r["file"] for r in paper.doc["rows"]) == [f"problems/paper/{p.name}" for p in PAPER_FILES]
    assert len(paper.result.rows) == len(PAPER_FILES)


@pytest.mark.slow
def test_paper_report_json_matches_markdown_summary(paper: _Paper) -> None:
    assert paper.doc["format"] == REPORT_FORMAT and paper.doc["columns"] == list(COLUMNS)
    summary = _table(paper.md, "## Summary")
    assert len(summary) == len(PAPER_FILES)
    for cells in summary:
        name = re.match(r"\[(.+?)\]\(#", cells[1]).group(1)
        row = paper.rows[name]
        assert cells[0] == row["claim"]
        assert cells[5] == row["why"].replace("|", "\\|")
        assert cells[5].startswith({True: "Agrees:", False: "Differs:"}[row["agrees"]])


@pytest.mark.slow
def test_glance_table_counts_the_readings_where_each_claim_holds(paper: _Paper) -> None:
    glance = {r[0]: r for r in _table(paper.md, "## Claims at a glance")}
    for cid in PAPER_CLAIMS:
        files = [p for p in PAPER_FILES if _claim_of(p) == cid]
        names = [load_problem(p).name for p in files]
        hold = [n for n in names if paper.rows[n]["agrees"] is True]
        fail = [n for n in names if paper.rows[n]["agrees"] is False]
        _, _, _, readings, holds_in, fails_in = glance[cid]
        assert int(readings) == len(files) > 0
        assert holds_in.startswith(f"{len(hold)} of {len(files)}")
        assert all(f"`{n}`" in holds_in for n in hold)
        assert all(f"`{n}`" in fails_in for n in fail)
        assert all(paper.rows[n]["claim"] == cid for n in names)


@pytest.mark.slow
def test_c6_fails_in_every_reading_with_the_rank_found_by_observability(paper: _Paper) -> None:
    c6 = [p for p in PAPER_FILES if _claim_of(p) == "C6"]
    assert len(c6) >= 2
    glance = {r[0]: r for r in _table(paper.md, "## Claims at a glance")}
    assert glance["C6"][4].startswith(f"0 of {len(c6)}")
    for path in c6:
        row = paper.rows[load_problem(path).name]
        assert row["agrees"] is False and row["why"].startswith("Differs:")
        assert row["rank"] == _rank(path)
    rank = _rank(PAPER / "c6-zero-alphas.toml")
    assert rank == 13
    row = paper.rows["c6-zero-alphas"]
    assert f"rank {rank}, not 14" in row["why"]
    assert row["finds"].startswith(f"rank {rank} of 16")
    assert row["verdict"] == "not_detectable" and "marginal, not Hurwitz" in row["why"]
    # Hautus: an unobservable eigenvalue on the imaginary axis refutes detectability.
    problem = load_problem(PAPER / "c6-zero-alphas.toml")
    rep = oc.observability(problem.system, problem.tolerances)
    assert max(complex(z).real for z in rep.unobservable_eigenvalues) >= -rep.stability_margin


@pytest.mark.slow
def test_every_claimed_rank_and_detectability_is_judged_from_the_model(paper: _Paper) -> None:
    for path in PAPER_FILES:
        problem = load_problem(path)
        row = paper.rows[problem.name]
        rep = oc.observability(problem.system, problem.tolerances)
        assert row["rank"] == rep.rank and row["n"] == problem.system.n
        claim = problem.expect.paper_claim
        m = re.search(r"\brank\s+(\d+)", claim)
        if m and int(m.group(1)) != rep.rank:
            assert row["agrees"] is False
            assert f"rank {rep.rank}, not {m.group(1)}" in row["why"]
        unobs = [complex(z) for z in rep.unobservable_eigenvalues]
        if unobs and max(z.real for z in unobs) >= -rep.stability_margin:
            assert row["verdict"] != "detectable"
        if re.search(r"\bdetectable", claim) and not re.search(r"not\s+detectable", claim):
            if row["verdict"] == "not_detectable":
                assert row["agrees"] is False and "not detectable:" in row["why"]
        if row["agrees"] is True:
            assert row["verdict"] == "detectable" or "not detectable" in claim


@pytest.mark.slow
def test_paper_report_figures_are_png_files_and_every_link_resolves(paper: _Paper) -> None:
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", paper.md)
    assert len(links) == len(set(links)) == len(PAPER_FILES)
    for link in links:
        path = paper.out / link
        assert path.is_file() and path.stat().st_size > 0, link
        assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert sorted(r["figure"] for r in paper.doc["rows"]) == sorted(links)
    assert {paper.out / link for link in links} <= set(paper.result.paths)


@pytest.mark.slow
def test_paper_report_header_command_and_progress(paper: _Paper) -> None:
    command = f"obscert report problems/paper -o {paper.out.as_posix()}/"
    assert f"regenerate with `{command}`" in paper.md and paper.doc["command"] == command
    calls = paper.calls  # type: ignore[attr-defined]
    n = len(PAPER_FILES)
    assert [c[:2] for c in calls] == [(i, n) for i in range(n + 1)] and calls[-1][2] == "done"


@pytest.mark.slow
def test_paper_report_c2_finding_and_x5(paper: _Paper) -> None:
    row = paper.rows["c2-equal-alphas-negative"]
    assert row["agrees"] is True and "the paper's x5" in row["why"]
    assert "C2 holds only on special parameter sets" in paper.md
    for path in (p for p in PAPER_FILES if _claim_of(p) == "C2"):
        problem = load_problem(path)
        assert f"`{problem.name}` (" in paper.md and paper.rows[problem.name]["rank"] == _rank(path)


# --------------------------------------------------------------------------- the committed report
def test_committed_report_is_regenerated_from_the_repository_root() -> None:
    md_path = ROOT / "reports" / "paper-reproduction.md"
    js_path = ROOT / "reports" / "paper-reproduction.json"
    md, js = md_path.read_text(encoding="utf-8"), js_path.read_text(encoding="utf-8")
    assert "regenerate with `obscert report problems/paper -o reports/`" in md
    assert json.loads(js)["command"] == "obscert report problems/paper -o reports/"
    for text in (md, js):
        assert not re.search(r"(?<![\w.])/(tmp|work|home|Users|root|var)/", text)
        assert str(ROOT) not in text
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md):
        assert (ROOT / "reports" / link).read_bytes()[:8] == PNG_SIGNATURE


# --------------------------------------------------------------------------- small reports
def test_report_over_an_explicit_matrix_problem_in_a_temporary_folder(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "one.toml").write_text(EXPLICIT, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    result = build_report(["mine"], "out")
    md = (tmp_path / "out" / "mine.md").read_text(encoding="utf-8")
    doc = json.loads((tmp_path / "out" / "mine.json").read_text(encoding="utf-8"))
    assert "regenerate with `obscert report mine -o out/`" in md
    assert doc["command"] == "obscert report mine -o out/"
    for text in (md, json.dumps(doc)):
        assert str(tmp_path) not in text and str(tmp_path.resolve()) not in text
    problem = load_problem(tmp_path / "mine" / "one.toml")
    rep = oc.observability(problem.system, problem.tolerances)
    (row,) = result.rows
    assert row.rank == rep.rank == 2 and row.n == 3 and row.claim == ""
    assert row.verdict == "detectable" and row.agrees is True and row.expectations_ok
    assert row.file == "mine/one.toml"
    assert "| problem | the file expects |" in md and "Claims at a glance" not in md
    assert "rank 2; detectable" in md and "states h;" in md
    figure = tmp_path / "out" / row.figure
    assert figure.read_bytes()[:8] == PNG_SIGNATURE
    assert set(result.paths) == {Path("out/mine.md"), Path("out/mine.json"), Path("out") / row.figure}


def test_report_over_part_of_a_folder_names_the_files_in_its_command(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    one = PAPER / "c1-single-channel.toml"
    paths = write_reports([load_problem(one)], tmp_path)
    md = (tmp_path / "paper-reproduction.md").read_text(encoding="utf-8")
    assert f"`obscert report problems/paper/c1-single-channel.toml -o {tmp_path.as_posix()}/`" in md
    assert "### C1: " in md and "### C6: " not in md
    assert [r[0] for r in _table(md, "## Claims at a glance")] == ["C1"]
    assert _rank(one) == 3 and "rank 3 of 3, observable, detectable" in md
    assert len(paths) == 3 and all(p.exists() for p in paths)


def test_command_line_quotes_and_relativises(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a b").mkdir()
    assert command_line([tmp_path / "a b"], tmp_path / "out") == "obscert report 'a b' -o out/"
    assert command_line([Path("/elsewhere/p")], Path(".")) == "obscert report /elsewhere/p -o ./"


# --------------------------------------------------------------------------- bad input
def test_empty_folder_and_missing_path_are_invalid_input(tmp_path: Path, capsys) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    out = tmp_path / "out"
    with pytest.raises(ProblemFileError, match="no problem files"):
        build_report([empty], out)
    with pytest.raises(ProblemFileError, match="no such file"):
        build_report([tmp_path / "missing"], out)
    assert not out.exists()
    assert run(["report", str(empty), "-o", str(out)]) == EXIT_CODES["invalid"]
    assert run(["report", str(tmp_path / "missing"), "-o", str(out)]) == EXIT_CODES["invalid"]
    assert "missing" in capsys.readouterr().err
    assert not out.exists()


def test_invalid_problem_file_is_invalid_input(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(EXPLICIT.replace("C = [[1.0, 0.0, 0.0]]", "C = [[1.0, 0.0]]"), encoding="utf-8")
    with pytest.raises(ProblemFileError):
        build_report([bad], tmp_path / "out")
    assert run(["--quiet", "report", str(bad), "-o", str(tmp_path / "out")]) == EXIT_CODES["invalid"]


# --------------------------------------------------------------------------- claim grammar, text
def test_reference_reads_rank_observability_detectability_and_states() -> None:
    c6 = load_problem(PAPER / "c6-zero-alphas.toml")
    ref = reference(c6)
    assert (ref.rank, ref.observable, ref.detectable, ref.states) == (14, False, True, ("dw_y", "dw_z"))
    assert claim_id(c6) == "C6"
    text = EXPLICIT.replace('[expect]\n', '[expect]\npaper_claim = "not observable; not detectable"\n')
    ref = reference(parse_problem(text))
    assert (ref.rank, ref.observable, ref.detectable, ref.states) == (None, False, False, ())
    ref = reference(parse_problem(EXPLICIT))
    assert (ref.rank, ref.observable, ref.detectable, ref.states) == (2, False, True, ("h",))
    assert ref.text == "rank 2; detectable"
    assert claim_id(parse_problem(EXPLICIT)) == ""


def test_text_helpers() -> None:
    assert compress_names(["dl1", "dl2", "dl3", "dl4", "dw_x"]) == "dl1-dl4, dw_x"
    assert compress_names(["a1", "a2", "b"]) == "a1, a2, b"
    assert fmt_eig(0j, 1e-9) == "0" and fmt_eig(1e-12 + 0j, 1e-9) == "~0"
    assert fmt_eig(complex(-0.5, 2.0), 0.0) == "-0.5 + 2i"
    assert fmt_eigs(np.zeros(3, dtype=complex), 0.0) == "0 (x3)"
    assert md_table(("a", "b"), [("x|y", "z\nw")]) == ["| a | b |", "|---|---|", "| x\\|y | z w |", ""]


FRAGILE = """\
[problem]
name = "fragile-explicit"
source = "test: a coupling 1.5 x the rank threshold"

[system]
A = [[-1.0, 1.5e-9], [1.5e-9, -0.5]]
C = [[1.0, 0.0]]
"""


@pytest.mark.slow
def test_report_case_facts_name_a_fragile_rank(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "fragile.toml").write_text(FRAGILE, encoding="utf-8")
    (tmp_path / "mine" / "calm.toml").write_text(FRAGILE.replace("1.5e-9", "1e-3").replace(
        "fragile-explicit", "calm-explicit"), encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    result = build_report(["mine"], "out")
    md = (tmp_path / "out" / "mine.md").read_text(encoding="utf-8")
    rows = {r.file: r for r in result.rows}
    assert "fragile rank: the neighbouring decision gives 1" in rows["mine/fragile.toml"].finds
    assert "fragile" not in rows["mine/calm.toml"].finds
    section = md[md.index("fragile-explicit"):]
    assert ("Fragile: decided within a factor 1.5 of the threshold; "
            "the neighbouring decision gives rank 1.") in section
    calm = md[md.index("### calm-explicit"):md.index("### fragile-explicit")] if md.index(
        "### calm-explicit") < md.index("### fragile-explicit") else md[md.index("### calm-explicit"):]
    assert "Fragile" not in calm


# --------------------------------------------------------------------------- rounding-level digits
def _stable_part(md: str) -> str:
    """The report without what legitimately differs between runs: the output folder in the
    regenerate command and the package versions table."""
    md = re.sub(r"obscert report (\S+) -o \S+/", r"obscert report \1 -o DIR/", md)
    return re.sub(r"\| package \| version \|\n(\|.*\|\n)+", "", md)


@pytest.mark.slow
def test_committed_report_is_what_this_machine_computes(paper: _Paper) -> None:
    """The committed Markdown, regenerated here (other CPU, other BLAS build), is identical:
    it shows no digit at rounding level.  (Regenerate with the command in its header.)"""
    committed = (ROOT / "reports" / "paper-reproduction.md").read_text(encoding="utf-8")
    assert _stable_part(paper.md) == _stable_part(committed)
    doc = json.loads((ROOT / "reports" / "paper-reproduction.json").read_text(encoding="utf-8"))
    shown = {r["problem"]: r["cells"] for r in doc["rows"]}
    assert shown == {name: row["cells"] for name, row in paper.rows.items()}


def _perturbed(problem, k: int):
    """The problem with every entry of A and C multiplied by (1 + k eps) (rounding level)."""
    import dataclasses

    eps = np.finfo(float).eps
    sys_ = problem.system
    return dataclasses.replace(problem, system=sys_.replace(A=np.asarray(sys_.A) * (1 + k * eps),
                                                            C=np.asarray(sys_.C) * (1 + k * eps)))


@pytest.mark.parametrize("name", ["c6-zero-alphas", "c2-equal-alphas-paper-sign", "c4-spatial-manoeuvre",
                                  "c5-level-stationary"])
def test_case_text_is_the_same_for_data_perturbed_at_rounding_level(name: str) -> None:
    from obscert.cli import format_summary
    from obscert.problems import evaluate_problem
    from obscert.report.comparison import certified_by
    from obscert.report.markdown import certificate_detail

    problem = load_problem(PAPER / f"{name}.toml")
    texts = set()
    for k in (0, 3, -5):
        p = _perturbed(problem, k) if k else problem
        outcome = evaluate_problem(p)
        rep, cert = outcome.report, outcome.certificate
        texts.add((format_summary(cert, rep), certificate_detail(rep, cert), certified_by(rep, cert)))
    assert len(texts) == 1, texts


def test_number_display_rules() -> None:
    from obscert.tolerances import fmt_lower, fmt_rate, fmt_small, fmt_upper

    assert fmt_small(5.3e-20) == fmt_small(2.6e-20) == "below 1e-12"
    assert fmt_small(2.6e-20, 19.6, scale_name="||A||") == "below 1e-12 * ||A||"
    assert fmt_small(0.0) == "0" and fmt_small(3.1e-5) == "3.1e-05"
    assert fmt_lower(2.7754e-06) == "2.77e-06" and fmt_upper(2.7714e-06) == "2.78e-06"
    assert fmt_lower(0.4) == "0.4" and fmt_upper(0.4) == "0.4"
    assert fmt_rate(6.92e-08, 19.6) == fmt_rate(6.62e-08, 19.6) == "a >= 6e-08"  # barely above 0
    assert fmt_rate(0.30828, 1.0) == "a >= 0.308"
    assert fmt_rate(0.95123, 1.0, discrete=True) == "rho <= 0.952"
    assert fmt_rate(0.9991234, 1.0, discrete=True) == "rho <= 0.999124"  # 3 digits would show 1


# --------------------------------------------------------------------------- data precision
@pytest.mark.slow
def test_every_case_shows_its_bracket_and_the_verdict_at_the_printed_precision(paper: _Paper) -> None:
    from obscert.report.claims import PRINTED_PRECISION
    from obscert.tolerances import fmt_bracket

    assert PRINTED_PRECISION == 1e-3
    table = _table(paper.md, "## Verdicts at the data's precision")
    assert len(table) == len(paper.rows)
    survived = 0
    for cells in table:
        name = re.match(r"\[([^\]]+)\]", cells[0]).group(1)
        row = paper.rows[name]
        lo, up = row["distance_lower"], row["distance_upper"]
        assert 0.0 <= lo <= up and row["data_rtol"] == 1e-9
        assert cells[2] == fmt_bracket(lo, up)
        # the bracket decides where it can, in the direction the verdict rules say
        if lo > PRINTED_PRECISION:
            assert row["coarse_verdict"] == "detectable" and row["coarse_by"] == "bracket"
        elif up <= PRINTED_PRECISION:
            assert row["coarse_verdict"] == "not_detectable" and row["coarse_by"] == "bracket"
        else:
            assert row["coarse_by"] == "certified at 0.001"
        assert cells[4] == ("yes" if row["coarse_verdict"] == row["verdict"] else "no")
        survived += cells[4] == "yes"
        assert f"- **Distance to non-detectability:** {fmt_bracket(lo, up)} relative" in paper.md
    assert f"{survived} of {len(table)} verdicts survive data_rtol = 0.001." in paper.md
    # a marginal mode is not detectable at any precision; the printed sins16 model is within
    # 1e-4 of a non-detectable one, so its verdict does not survive 1e-3
    assert paper.rows["c6-zero-alphas"]["coarse_verdict"] == "not_detectable"
    c4 = paper.rows["c4-spatial-manoeuvre"]
    assert c4["verdict"] == "detectable" and c4["coarse_verdict"] == "not_detectable"
    assert c4["distance_upper"] < 1e-3


SCALED = """\
[problem]
name = "scaled-rank"
source = "test: modes at -1000 and -500 along the diagonals, the second unseen"

[system]
A = [[-750.0, -250.0], [-250.0, -750.0]]
C = [[1.0, 1.0]]
"""


def test_rank_evidence_is_shown_relative_to_its_scale_once(tmp_path: Path) -> None:
    # the evidence holds values relative to max(||A||, ||C||) = 1000: the report shows them
    # as they are (they were once divided by the scale a second time)
    path = tmp_path / "scaled.toml"
    path.write_text(SCALED, encoding="utf-8")
    written = write_reports([load_problem(path)], tmp_path / "out")
    md = next(p for p in written if p.suffix == ".md").read_text(encoding="utf-8")
    ev = oc.observability(load_problem(path).system).rank_evidence
    line = next(ln for ln in md.splitlines() if ln.startswith("- **Rank:**"))
    assert f"smallest kept {ev.smallest_kept:.1e}" in line
    assert "largest dropped below 1e-12 (rounding level)" in line
