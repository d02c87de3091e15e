"""The ``[synthesize]`` table: matrices, region parts and vertex systems."""

from __future__ import annotations

import numpy as np

from obscert.models import sins16
from obscert.problems import (
    parse_problem,
)


def test_synthesize_options_region_and_vertices() -> None:
    text = """
[problem]
name = "multi"
[model]
builder = "sins16"
params = { alpha_gyro = -0.01, alpha_accel = -0.01 }
[synthesize]
objective = "region"
decay_rate = 1
max_gain_norm = 100
Q = [[1, 0], [0, 2]]
[synthesize.region]
half_plane = 0.001
disk = [-1.0, 2]
[[synthesize.vertices]]
angles = [0.0, 0.0, 0.0]
[[synthesize.vertices]]
angles = [0.1, 0.2, 0.1]
alpha_gyro = -0.02
"""
    opts = parse_problem(text).synthesize
    assert opts.objective == "region" and opts.decay_rate == 1.0 and opts.max_gain_norm == 100.0
    assert opts.Q is not None and not opts.Q.flags.writeable
    np.testing.assert_array_equal(opts.Q, [[1.0, 0.0], [0.0, 2.0]])
    assert dict(opts.region) == {"half_plane": 0.001, "disk": (-1.0, 2.0)}
    assert len(opts.vertices) == 2 == len(opts.vertex_params)
    want0 = sins16(alpha_gyro=-0.01, alpha_accel=-0.01, angles=(0.0, 0.0, 0.0))
    want1 = sins16(alpha_gyro=-0.02, alpha_accel=-0.01, angles=(0.1, 0.2, 0.1))
    assert opts.vertices[0].fingerprint() == want0.fingerprint()
    assert opts.vertices[1].fingerprint() == want1.fingerprint()
