"""Sweep files: the certify options table reaches every point (``robust = false``), the
fingerprint follows it, bad option values name the key."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

pytest.importorskip("pyarrow")

import obscert as oc  # noqa: E402
from obscert.errors import ProblemFileError  # noqa: E402
from obscert.sweep import load_sweep, run_spec  # noqa: E402

STABLE, ZERO = [-0.001, -0.04, -0.025], [0.0, 0.0, 0.0]
GRID = {"angles": [[0.3, -0.2, 0.4], [0.0, 0.6, -1.1]], "alpha_gyro": [STABLE, ZERO]}
FIXED = {"measure": ["velocity", "position"]}


def _file(path: Path, certify: str) -> Path:
    path.write_text(f"""[sweep]
name = "fast"
builder = "sins16"
fixed = {{ measure = ["velocity", "position"] }}
[sweep.grid]
angles = {GRID["angles"]}
alpha_gyro = {GRID["alpha_gyro"]}
[sweep.run]
{certify}
""", encoding="utf-8")
    return path


def _alone(**certify: object) -> list[tuple]:
    out = []
    for combo in itertools.product(*GRID.values()):
        cert = oc.certify_detectability(oc.models.sins16(**FIXED, **dict(zip(GRID, combo))), **certify)
        out.append((str(cert.verdict), cert.distance.lower, cert.distance.upper))
    return out


def test_robust_false_reaches_every_point_and_keeps_the_bracket(tmp_path: Path) -> None:
    spec = load_sweep(_file(tmp_path / "s.toml", "certify = { robust = false }"))
    assert dict(spec.certify) == {"robust": False}
    res = run_spec(spec, executor="serial", out=tmp_path / "out")
    t = res.table
    got = list(zip(t.column("verdict").to_pylist(), t.column("distance_lower").to_pylist(),
                   t.column("distance_upper").to_pylist()))
    want = _alone(robust=False)
    assert [g[0] for g in got] == [w[0] for w in want] == \
        ["detectable", "not_detectable", "detectable", "not_detectable"]
    # the plain certificate's own bracket, not the robust one, in every row
    for (_, lo, hi), (_, wlo, whi) in zip(got, want):
        assert lo is not None and hi is not None and lo <= hi
        assert lo == pytest.approx(wlo, rel=1e-9) and hi == pytest.approx(whi, rel=1e-9)
    robust = [w[1] for w in _alone()]
    assert any(lo != pytest.approx(r, rel=1e-3) for (_, lo, _), r in zip(got, robust))
    detectable = [r for r in t.to_pylist() if r["verdict"] == "detectable"]
    assert all(r["decay_rate"] is not None and r["decay_rate"] > 0 for r in detectable)


def test_certify_options_change_the_fingerprint(tmp_path: Path) -> None:
    fast = load_sweep(_file(tmp_path / "a.toml", "certify = { robust = false }"))
    default = load_sweep(_file(tmp_path / "b.toml", ""))
    explicit = load_sweep(_file(tmp_path / "c.toml", "certify = { robust = true }"))
    assert fast.fingerprint != default.fingerprint
    assert dict(default.certify) == {} and dict(explicit.certify) == {"robust": True}
    # a run with other certify options does not reuse the chunks of the first
    run_spec(fast, executor="serial", out=tmp_path / "out")
    with pytest.raises(ProblemFileError, match="different sweep"):
        run_spec(default, executor="serial", out=tmp_path / "out")


def test_a_non_boolean_robust_names_the_certify_key(tmp_path: Path) -> None:
    path = _file(tmp_path / "bad.toml", 'certify = { robust = "no" }')
    with pytest.raises(ProblemFileError) as info:
        load_sweep(path)
    assert info.value.key == "sweep.run.certify" and "robust must be a boolean" in str(info.value)
    assert info.value.line == 9


def test_parser_limits_in_a_sweep_file_name_line_and_key(tmp_path):
    from obscert.errors import ProblemFileError
    from obscert.sweep.sweep_file import parse_sweep

    deep = '[sweep]\nname = "s"\nbuilder = "sins16"\n[sweep.grid]\ng = ' + "[" * 2000 + "]" * 2000 + "\n"
    with pytest.raises(ProblemFileError, match="nested too deeply .*sweep files need") as info:
        parse_sweep(deep, "deep.toml")
    assert info.value.line == 5 and info.value.key == "sweep.grid.g"


def test_an_unreadable_sweep_file_is_named(tmp_path) -> None:
    with pytest.raises(ProblemFileError, match="cannot read sweep file") as info:
        load_sweep(tmp_path / "missing.toml")
    assert "missing.toml" in str(info.value)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"[sweep]\nname = \"caf\xe9\"\n")
    with pytest.raises(ProblemFileError, match="cannot read sweep file"):
        load_sweep(bad)
