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


def test_lazy_evidence_is_computed_under_the_blas_thread_limit(monkeypatch):
    import contextlib

    from obscert.structure import observability_report

    entered: list[str] = []
    real = observability_report.blas_thread_limit

    @contextlib.contextmanager
    def recording(threads=None):
        entered.append("limit")
        with real(threads) as n:
            yield n

    monkeypatch.setattr(observability_report, "blas_thread_limit", recording)
    rng = np.random.default_rng(5)
    sys = oc.LinearSystem(rng.standard_normal((4, 4)), rng.standard_normal((1, 4)),
                          B=rng.standard_normal((4, 1)))
    rep = observability(sys)       # returns: the evidence is computed after the call
    entered.clear()
    assert len(rep.modes) == 4
    assert entered == ["limit"]
    assert rep.decomposition is not None and rep.four_part is not None
    assert entered == ["limit"] * 3
