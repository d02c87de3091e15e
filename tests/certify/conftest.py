"""Certificates shared by the certificate and records tests, and a bit-level comparison."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import obscert as oc
from obscert.certify.certificate import DetectabilityCertificate
from obscert.models import single_channel_augmented, sins16
from obscert.testing.planted import planted_system


def _same_bits(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.fixture(scope="package")
def same_bits() -> Callable[[Any, Any], bool]:
    """Equal shape, dtype and bytes (``None`` only equals ``None``)."""
    return _same_bits


@pytest.fixture(scope="package")
def certs() -> dict[str, DetectabilityCertificate]:
    out = {
        "detectable": oc.certify_detectability(single_channel_augmented(-0.1, -0.1)),
        "not_detectable": oc.certify_detectability(single_channel_augmented(0.01, 0.01)),
        "exact_witness": oc.certify_detectability(
            sins16(alpha_gyro=(0.0, 0.0, 0.0), alpha_accel=(0.0, 0.0, 0.0))),
        # a marginal mode is not detectable within the data's precision; about the
        # binary64 numbers alone (robust=False) it stays undecided
        "inconclusive": oc.certify_detectability(
            planted_system(8, [0.0, -0.5], rng=np.random.default_rng(7)).system, robust=False),
        "discrete_detectable": oc.certify_detectability(
            planted_system(6, [0.5, -0.3], dt=0.1, rng=np.random.default_rng(2)).system),
        "discrete_not_detectable": oc.certify_detectability(
            planted_system(6, [1.5], dt=0.1, rng=np.random.default_rng(2)).system),
    }
    expected = {"detectable": "detectable", "not_detectable": "not_detectable",
                "exact_witness": "not_detectable", "inconclusive": "inconclusive",
                "discrete_detectable": "detectable", "discrete_not_detectable": "not_detectable"}
    for key, cert in out.items():
        assert cert.verdict == expected[key], (key, cert.reason)
    assert out["exact_witness"].witness.rational is not None
    assert out["not_detectable"].witness.rational is None
    return out
