"""Tests of the Gauss-Markov augmentation (obscert.models.markov)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.models import gauss_markov_augment, rates_from_taus, single_channel, single_channel_augmented
from obscert.system import LinearSystem

RNG_SEED = 1979  # Maybeck, vol. 1


def random_system(rng, n=4, p=2, m=3, dt=None):
    return LinearSystem(
        rng.standard_normal((n, n)), rng.standard_normal((p, n)),
        B=rng.standard_normal((n, m)), D=rng.standard_normal((p, m)), dt=dt,
        input_names=[f"u{j}" for j in range(m)],
    )


def transfer(sys, s):
    """Transfer matrix C (sI - A)^-1 B + D at the complex point s (z for discrete time)."""
    return sys.C @ np.linalg.solve(s * np.eye(sys.n) - sys.A, sys.B) + sys.D


@pytest.mark.parametrize("include, inputs", [
    (("gyro", "accel"), ["d_omega", "d_w"]),
    (("gyro",), ["d_omega"]),
    (("accel",), ["d_w"]),
])
def test_single_channel_augmented_is_an_augmentation(include, inputs):
    alphas = {"gyro": -0.03, "accel": 0.02}
    direct = single_channel_augmented(alphas["gyro"], alphas["accel"], include=include)
    noise = {"d_omega": "xi_omega", "d_w": "xi_w"}
    augmented = gauss_markov_augment(
        single_channel(), inputs,
        alphas=[alphas["gyro" if nm == "d_omega" else "accel"] for nm in inputs],
        noise_names=[noise[nm] for nm in inputs],
    )
    assert augmented.fingerprint() == direct.fingerprint()
    assert augmented.state_names == direct.state_names
    assert augmented.input_names == direct.input_names
    assert augmented.output_names == direct.output_names


def test_block_structure_continuous():
    rng = np.random.default_rng(RNG_SEED)
    sys = random_system(rng)
    aug = gauss_markov_augment(sys, ["u2", 0], alphas=[-0.5, 0.25])
    n = sys.n
    np.testing.assert_array_equal(aug.A[:n, :n], sys.A)
    np.testing.assert_array_equal(aug.A[:n, n:], sys.B[:, [2, 0]])
    np.testing.assert_array_equal(aug.A[n:, :n], 0.0)
    np.testing.assert_array_equal(aug.A[n:, n:], np.diag([-0.5, 0.25]))
    np.testing.assert_array_equal(aug.B, np.block([[sys.B[:, [1]], np.zeros((n, 2))],
                                                   [np.zeros((2, 1)), np.eye(2)]]))
    np.testing.assert_array_equal(aug.C, np.hstack([sys.C, sys.D[:, [2, 0]]]))
    np.testing.assert_array_equal(aug.D, np.hstack([sys.D[:, [1]], np.zeros((2, 2))]))
    assert aug.state_names == sys.state_names + ("u2", "u0")
    assert aug.input_names == ("u1", "xi_u2", "xi_u0")


def test_transfer_function_is_input_shaping():
    """y = G_sel(s) diag(1/(s - alpha)) xi + G_keep(s) u_keep: the Markov states are
    first-order filters in front of the selected input channels."""
    rng = np.random.default_rng(RNG_SEED)
    sys = random_system(rng)
    alphas = np.array([-0.7, 1.3])
    aug = gauss_markov_augment(sys, [1, 2], alphas=alphas)
    for s in rng.standard_normal(4) + 1j * rng.standard_normal(4):
        g_orig, g_aug = transfer(sys, s), transfer(aug, s)
        np.testing.assert_allclose(g_aug[:, 0], g_orig[:, 0], rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g_aug[:, 1:], g_orig[:, 1:] / (s - alphas), rtol=1e-10, atol=1e-12)


def test_discrete_time_uses_exact_discretisation():
    rng = np.random.default_rng(RNG_SEED)
    sys = random_system(rng, dt=0.1)
    aug = gauss_markov_augment(sys, ["u0"], taus=2.0)
    assert aug.dt == 0.1
    assert aug.A[-1, -1] == pytest.approx(math.exp(-0.1 / 2.0), rel=1e-15)


def test_taus_and_rates():
    np.testing.assert_allclose(rates_from_taus("tau", [2.0, math.inf, 0.5], 3), [-0.5, 0.0, -2.0], rtol=1e-15)
    np.testing.assert_allclose(rates_from_taus("tau", 4, 2), [-0.25, -0.25], rtol=1e-15)
    sys = random_system(np.random.default_rng(RNG_SEED))
    aug = gauss_markov_augment(sys, ["u1", "u2"], taus=[10.0, math.inf])
    np.testing.assert_array_equal(np.diag(aug.A[-2:, -2:]), [-0.1, 0.0])


def test_empty_selection_and_all_inputs():
    sys = random_system(np.random.default_rng(RNG_SEED))
    same = gauss_markov_augment(sys, [], alphas=[])
    assert same.fingerprint() == sys.fingerprint()
    no_d = LinearSystem(sys.A, sys.C, B=sys.B, input_names=sys.input_names)
    full = gauss_markov_augment(no_d, [0, 1, 2], alphas=0.0)
    assert full.input_names == ("xi_u0", "xi_u1", "xi_u2")
    assert full.n == 7
    np.testing.assert_array_equal(full.A[4:, 4:], 0.0)


def test_custom_names():
    sys = random_system(np.random.default_rng(RNG_SEED))
    aug = gauss_markov_augment(sys, ["u0"], alphas=-1.0, state_names=["bias"], noise_names=["w_bias"])
    assert aug.state_names[-1] == "bias" and aug.input_names[-1] == "w_bias"


@pytest.mark.parametrize("inputs, kwargs, message", [
    (["u0"], {}, "exactly one"),
    (["u0"], {"alphas": 1.0, "taus": 1.0}, "exactly one"),
    (["nope"], {"alphas": 1.0}, "not an input"),
    ([7], {"alphas": 1.0}, "out of range"),
    ([True], {"alphas": 1.0}, "names or column indices"),
    (["u0", 0], {"alphas": 1.0}, "more than once"),
    ("u0", {"alphas": 1.0}, "sequence"),
    (["u0", "u1"], {"alphas": [1.0]}, "alphas"),
    (["u0"], {"alphas": [math.nan]}, "alphas"),
    (["u0"], {"taus": -3.0}, "taus"),
    (["u0"], {"taus": 0.0}, "taus"),
    (["u0"], {"alphas": 1.0, "state_names": ["x0"]}, "already name states"),
    (["u0"], {"alphas": 1.0, "noise_names": ["a", "b"]}, "noise_names"),
])
def test_rejects(inputs, kwargs, message):
    sys = random_system(np.random.default_rng(RNG_SEED))
    with pytest.raises(ModelError, match=message):
        gauss_markov_augment(sys, inputs, **kwargs)


def test_rejects_non_system():
    with pytest.raises(ModelError, match="LinearSystem"):
        gauss_markov_augment(np.eye(2), [0], alphas=1.0)
