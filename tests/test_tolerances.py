"""Tolerances: defaults, validation, the stability margin, immutability."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.tolerances import DEFAULT_TOLERANCES, Tolerances

FIELDS = ("rank_rtol", "gap_warn", "stability_rtol", "stability_atol")


def test_defaults():
    t = Tolerances()
    assert (t.rank_rtol, t.gap_warn, t.stability_rtol, t.stability_atol) == (1e-9, 1e3, 1e-8, 0.0)
    assert DEFAULT_TOLERANCES == t


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", [-1e-12, -1.0, float("nan"), float("inf"), -float("inf")],
                         ids=["tiny-negative", "negative", "nan", "inf", "-inf"])
def test_non_finite_or_negative_rejected(name, bad):
    with pytest.raises(ModelError, match=f"tolerance {name} must be finite and >= 0"):
        Tolerances(**{name: bad})


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", ["1e-9", None, True, False, 1e-9j, [1e-9]],
                         ids=["str", "None", "True", "False", "complex", "list"])
def test_non_real_rejected(name, bad):
    with pytest.raises(ModelError, match=f"tolerance {name} must be a real number"):
        Tolerances(**{name: bad})


@pytest.mark.parametrize("bad", [1.0, 1, 2.5])
def test_rank_rtol_must_be_below_one(bad):
    with pytest.raises(ModelError, match="rank_rtol must be < 1"):
        Tolerances(rank_rtol=bad)


def test_boundary_values_accepted():
    t = Tolerances(rank_rtol=0.0, gap_warn=0, stability_rtol=0.0, stability_atol=0.0)
    assert t.rank_rtol == 0.0 and t.gap_warn == 0
    assert Tolerances(rank_rtol=float(np.nextafter(1.0, 0.0))).rank_rtol < 1.0
    assert Tolerances(rank_rtol=np.float64(1e-6)).rank_rtol == 1e-6


def test_immutable_and_hashable():
    t = Tolerances()
    for name in FIELDS:
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(t, name, 0.5)
    assert hash(t) == hash(Tolerances())
    assert Tolerances(rank_rtol=1e-10) != t


def test_with_returns_a_validated_copy():
    t = Tolerances()
    u = t.with_(stability_rtol=1e-6, stability_atol=1e-3)
    assert u is not t and u.stability_rtol == 1e-6 and u.stability_atol == 1e-3
    assert u.rank_rtol == t.rank_rtol and u.gap_warn == t.gap_warn
    assert t.stability_rtol == 1e-8  # the original is unchanged
    with pytest.raises(ModelError, match="stability_atol"):
        t.with_(stability_atol=-1.0)
    with pytest.raises(ModelError, match="rank_rtol must be < 1"):
        t.with_(rank_rtol=1.0)
    with pytest.raises(TypeError):
        t.with_(nonsense=1.0)


@pytest.mark.parametrize("rtol, atol, norm_a, expected", [
    (1e-8, 0.0, 100.0, 1e-6),      # relative part dominates
    (1e-8, 1e-3, 100.0, 1e-3),     # absolute part dominates
    (1e-8, 0.0, 0.0, 0.0),         # zero matrix: no band without an absolute margin
    (0.0, 2e-5, 7.0, 2e-5),
])
def test_continuous_margin_scales_with_the_norm(rtol, atol, norm_a, expected):
    t = Tolerances(stability_rtol=rtol, stability_atol=atol)
    assert t.stability_margin(norm_a, discrete=False) == expected


@pytest.mark.parametrize("rtol, atol, expected", [(1e-8, 0.0, 1e-8), (1e-8, 1e-3, 1e-3),
                                                  (0.0, 0.0, 0.0)])
@pytest.mark.parametrize("norm_a", [0.0, 1.0, 1e6])
def test_discrete_margin_ignores_the_norm(rtol, atol, expected, norm_a):
    t = Tolerances(stability_rtol=rtol, stability_atol=atol)
    assert t.stability_margin(norm_a, discrete=True) == expected


def test_continuous_and_discrete_margins_differ_for_a_large_matrix():
    t = Tolerances()
    assert t.stability_margin(1e4, discrete=False) == pytest.approx(1e-4, rel=1e-15)
    assert t.stability_margin(1e4, discrete=True) == 1e-8


@pytest.mark.parametrize("value", [np.float32(1e-6), np.int64(0)], ids=["float32", "int64"])
def test_numpy_real_scalars_accepted(value):
    t = Tolerances(stability_atol=value)
    assert t.stability_atol == float(value)


def test_fmt_bracket_rounds_outward_and_hides_rounding_level_digits() -> None:
    from obscert.tolerances import fmt_bracket

    assert fmt_bracket(1.5868e-05, 7.9479e-05) == "[1.5e-05, 8e-05]"
    assert fmt_bracket(1.5868e-05, 7.9479e-05, 3) == "[1.58e-05, 7.95e-05]"
    # a marginal mode: the witness bound is at rounding level, shown as a weaker true bound
    assert fmt_bracket(0.0, 1.1566976869630922e-16) == "[0, 1e-12]"
    assert fmt_bracket(3e-17, 0.5) == "[0, 0.5]"
    assert fmt_bracket(0.0, float("inf")) == "[0, not proven]"
    assert fmt_bracket(0.0, 0.0) == "[0, 0]"


# ------------------------------------------------------------ no bare threshold in a function
SRC = Path(__file__).resolve().parents[1] / "src"

def small_literals(text: str) -> list[tuple[int, str]]:
    """``(line, literal as written)`` of every float literal in a function body that is below
    ``1e-3`` in magnitude (zero excepted) or written with an exponent (``1e-8``, ``1e3``)."""
    tree = ast.parse(text)
    found: dict[int, tuple[int, int, str]] = {}
    for func in ast.walk(tree):
        if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        for stmt in (func.body if isinstance(func.body, list) else [func.body]):
            for node in ast.walk(stmt):
                if isinstance(node, ast.Constant) and isinstance(node.value, float):
                    written = ast.get_source_segment(text, node) or ""
                    if (node.value != 0.0 and abs(node.value) < 1e-3) or "e" in written.lower():
                        found[id(node)] = (node.lineno, node.col_offset, written)
    return [(line, written) for line, _, written in sorted(found.values())]


def test_no_small_literal_inside_a_function_outside_tolerances() -> None:
    bad = []
    for path in sorted((SRC / "obscert").rglob("*.py")):
        if path.name == "tolerances.py":
            continue
        module = ".".join(path.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
        bad += [f"{module}:{line}: {written}" for line, written in small_literals(path.read_text())]
    assert not bad, ("numbers inside functions: name them at the top of the module with the "
                     "reason, or make them Tolerances fields:\n" + "\n".join(bad))


def test_the_literal_checker_sees_bodies_only() -> None:
    code = ("X = 1e-9\n"
            "def f(rtol=1e-9):\n    y = 2.5e-4 * rtol + 0.5\n    return lambda t: t > 1e3 or t < 0.001\n")
    assert small_literals(code) == [(3, "2.5e-4"), (4, "1e3")]
