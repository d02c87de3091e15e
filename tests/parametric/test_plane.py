"""Points of sets in two parameters: finite sets solved, curves' real points found or left open."""

from __future__ import annotations

from flint import fmpq

from obscert.parametric.fraction_free import Budget
from obscert.parametric.plane import plane_points
from obscert.parametric.rational_functions import parameter_context

CTX = parameter_context(("x", "y"))
X, Y = CTX.gens()


def _points(split: object) -> set[tuple[str, str, str, str]]:
    return {(p.solved, str(p.phi), p.root_of, str(p.r)) for p in split.points}  # type: ignore[attr-defined]


def test_a_conic_with_one_real_point() -> None:
    conic = 10001 * X**2 - 20000 * X * Y + 10001 * Y**2 - 1960 * X - 1960 * Y + 1920800
    split = plane_points([conic], Budget())
    assert not split.undecided and split.no_real == (conic,)
    assert len(split.points) == 1
    (p,) = split.points
    assert p.r.degree() == 1 and p.phi.degree() == 0
    assert p.phi.coeffs()[0] == 980 and -p.r.coeffs()[0] / p.r.coeffs()[1] == 980
    assert conic(fmpq(980), fmpq(980)) == 0


def test_a_curve_without_real_points_and_one_with_a_branch() -> None:
    empty = plane_points([X**2 + Y**2 + 1], Budget())
    assert not empty.points and not empty.undecided and len(empty.no_real) == 1
    circle = plane_points([X**2 + Y**2 - 1], Budget())
    assert circle.undecided == ((X**2 + Y**2 - 1,),) and not circle.no_real
    lines = plane_points([Y**2 + 1], Budget())  # y = +-i: no real point
    assert lines.no_real and not lines.undecided
    assert plane_points([Y**2 - 2], Budget()).undecided  # real lines y = +-sqrt 2


def test_finite_sets_over_number_fields_and_rational_fibres() -> None:
    split = plane_points([X**2 - 2, X * Y - 1], Budget())  # (+-sqrt 2, +-1/sqrt 2)
    assert not split.undecided and len(split.points) == 1
    (p,) = split.points
    theta_sq = 2 if p.root_of == "x" else fmpq(1, 2)
    assert p.r.degree() == 2 and p.r.coeffs()[0] == -theta_sq and p.real
    # two common factors pairwise, none overall: the points of x = y on the circle and hyperbola
    shared = plane_points([(X**2 + Y**2 - 2) * (X - Y), (X * Y - 1) * (X - Y)], Budget())
    assert shared.undecided == ((X - Y,),)  # the line x = y itself: a real branch
    assert {(p.phi.coeffs()[0], p.r.coeffs()[0]) for p in shared.points} == {(1, -1), (-1, 1)}
    # v rational, two points in its fibre: x^2 = 2 over y = 0
    fibre = plane_points([X**2 - 2, Y], Budget())
    assert not fibre.undecided and len(fibre.points) == 1 and fibre.points[0].root_of == "x"
    assert plane_points([X**2 + 1, Y - 1], Budget()).points[0].real is False
