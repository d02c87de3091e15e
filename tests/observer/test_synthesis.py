"""Tests of obscert.observer: argument and vertex validation, and the names it re-exports.

The designs themselves are tested in tests/observer/test_lmi_design.py (decay, region, vertices,
gain bound, solver outcomes), tests/observer/test_h2_hinf.py (H2, H-infinity) and the
result type in tests/observer/test_design.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import obscert.observer.design as observer_design
import obscert.observer.synthesis as observer
from obscert.errors import ModelError
from obscert.lmi.regions import half_plane, sector
from obscert.observer.synthesis import synthesize_observer
from obscert.testing.planted import planted_system


@pytest.fixture(scope="module")
def planted_ct():
    """Continuous time, unobservable eigenvalues -0.5, -1.0, state scales spread 100x."""
    return planted_system(6, [-0.5, -1.0], spread=100.0, rng=np.random.default_rng(1))


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, message", [
    (dict(objective="lqr"), "objective must be one of"),
    (dict(objective="decay", region=half_plane(0.0)), "does not use region"),
    (dict(objective="region"), "needs region"),
    (dict(objective="region", region=half_plane(-1.0)), "not provably inside"),
    (dict(objective="region", region=sector(0.2), decay_rate=0.1), "does not use decay_rate"),
    (dict(objective="decay", Q=np.eye(2)), "does not use Q"),
    (dict(objective="decay", decay_rate=-0.1), "decay_rate"),
    (dict(objective="decay", max_gain_norm=-1.0), "max_gain_norm"),
    (dict(objective="decay", maximize_decay=1), "maximize_decay"),
    (dict(objective="h2", Q=np.eye(1)), "needs the noise covariances"),
    (dict(objective="h2", Q=np.eye(1), R=np.eye(1)), "needs the noise input matrix"),
    (dict(objective="hinf", max_gain_norm=1.0), "does not use max_gain_norm"),
])
def test_bad_arguments_raise(planted_ct, kwargs, message):
    with pytest.raises(ModelError, match=message):
        synthesize_observer(planted_ct.system, **kwargs)


def test_bad_vertices_raise(planted_ct):
    s = planted_ct.system
    discrete = planted_system(6, [0.5, -0.3], dt=0.1, spread=10.0, rng=np.random.default_rng(2))
    other = planted_system(6, [-0.5, -1.0], rng=np.random.default_rng(3)).system
    with pytest.raises(ModelError, match="one of the vertices"):
        synthesize_observer(s, vertices=[other])
    with pytest.raises(ModelError, match="time domain"):
        synthesize_observer(s, vertices=[s, s.replace(dt=0.1)])
    with pytest.raises(ModelError, match="n=4"):
        synthesize_observer(s, vertices=[s, planted_system(4, [-1.0]).system])
    with pytest.raises(ModelError, match="does not support vertices"):
        synthesize_observer(s, "h2", Q=np.eye(1), R=np.eye(s.p), G=np.ones((6, 1)), vertices=[s, other])
    with pytest.raises(ModelError, match="unit disk"):
        synthesize_observer(discrete.system, "region", region=half_plane(0.1))
    with pytest.raises(TypeError):
        synthesize_observer(np.eye(2))


# --------------------------------------------------------------------------- re-exports
def test_design_names_are_re_exported_from_observer():
    for name in ("DesignVerdict", "ObserverDesign", "DESIGN_FORMAT", "DESIGN_VERSION"):
        assert getattr(observer, name) is getattr(observer_design, name)


def test_objective_keyword_table_names_real_keywords_and_covers_every_objective():
    import inspect

    from obscert.observer.synthesis import OBJECTIVE_KEYWORDS, OBJECTIVES

    params = set(inspect.signature(synthesize_observer).parameters)
    assert set(OBJECTIVE_KEYWORDS) == set(OBJECTIVES)
    for keys in OBJECTIVE_KEYWORDS.values():
        assert keys <= params
