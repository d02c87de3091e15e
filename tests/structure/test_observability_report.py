"""The observability report's lazily evaluated evidence: the four-part decomposition (seed eq. 9)."""

from __future__ import annotations

import numpy as np

import obscert as oc
from obscert.structure import observability


def test_four_part_decomposition_pattern():
    rng = np.random.default_rng(3)
    # x0: controllable+observable, x1: controllable, unobservable, x2: neither, x3: observable only
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    B = np.array([[1.0], [1.0], [0.0], [0.0]])
    C = np.array([[1.0, 0.0, 0.0, 1.0]])
    Q = np.linalg.qr(rng.standard_normal((4, 4)))[0]
    sys = oc.LinearSystem(Q @ A @ Q.T, C @ Q.T, B=Q @ B)
    fp = observability(sys).four_part
    assert fp is not None
    assert fp.dims == {"co": 1, "c_uo": 1, "uc_uo": 1, "uc_o": 1}
    assert fp.residual < 1e-12
