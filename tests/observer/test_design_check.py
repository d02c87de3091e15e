"""Tests of obscert.observer.design_check: obstructions, and the region names it re-exports.

Region residual bounds and region checks are tested in tests/observer/test_region_check.py; whole
designs are re-checked throughout tests/observer/test_lmi_design.py and tests/observer/test_h2_hinf.py.
"""

from __future__ import annotations

import numpy as np

import obscert.observer.design_check as observer_verify
import obscert.observer.region_check as region_verify
from obscert.lmi.regions import half_plane
from obscert.observer.design_check import find_obstruction
from obscert.structure import observability
from obscert.testing.planted import planted_system
from obscert.tolerances import DEFAULT_TOLERANCES


def test_obstruction_outside_and_near_the_region():
    ps = planted_system(5, [-0.3, -2.0], rng=np.random.default_rng(34))
    sys = ps.system
    rep = [observability(sys)]
    w, near = find_obstruction((sys,), rep, half_plane(1.0), DEFAULT_TOLERANCES)
    assert w is not None and abs(w.eigenvalue + 0.3) < 1e-9 and w.depth < 0
    assert w.backward_error <= DEFAULT_TOLERANCES.rank_rtol
    w, near = find_obstruction((sys,), rep, half_plane(0.1), DEFAULT_TOLERANCES)
    assert w is None and near == []
    eig = complex(rep[0].unobservable_eigenvalues[np.argmax(rep[0].unobservable_eigenvalues.real)])
    w, near = find_obstruction((sys,), rep, half_plane(-eig.real), DEFAULT_TOLERANCES)
    assert w is None and len(near) == 1 and "within the stability margin" in near[0]


def test_region_names_are_re_exported_from_observer_verify():
    for name in ("RegionCheck", "region_residual", "region_residual_exact", "verify_region",
                 "eigenvalue_depth", "EIGENVALUE_CONSISTENCY_RTOL"):
        assert getattr(observer_verify, name) is getattr(region_verify, name)
