"""Tests of obscert.export.c_header: the C header compiles, reproduces the gain, says when forced."""

from __future__ import annotations

import dataclasses
import shutil
import subprocess

import numpy as np
import pytest

import obscert as oc
from obscert.arrays import frozen
from obscert.export.gain import export_gain
from obscert.export.json_document import load_exported_json
from obscert.export.rounding import ExportError
from obscert.models import sins16
from obscert.testing.planted import planted_system
from obscert.verify import verify_lyapunov

NEGATIVE = dict(alpha_gyro=(-0.001, -0.04, -0.025), alpha_accel=(-0.001, -0.04, -0.025))
CC = shutil.which("cc") or shutil.which("gcc")


@pytest.fixture(scope="module")
def sins_cert():
    return oc.certify_detectability(sins16(**NEGATIVE))


def _planted_cert(dt):
    pl = planted_system(6, [0.5] if dt else [-0.5], p=2, dt=dt, rng=np.random.default_rng(5))
    return oc.certify_detectability(pl.system)


def _bits(a, dtype):
    return np.ascontiguousarray(a, dtype=dtype).view(np.uint32 if dtype == "float32" else np.uint64)


def _best_rate(sys, P, L):
    """The largest rate this (P, L) satisfies (eigenvalue of the normalised residual)."""
    F = sys.A - L @ sys.C
    Li = np.linalg.inv(np.linalg.cholesky(P))
    if sys.discrete:
        M = Li @ F.T @ P @ F @ Li.T
        return float(np.sqrt(np.max(np.linalg.eigvalsh(0.5 * (M + M.T)))))
    M = Li @ (F.T @ P + P @ F) @ Li.T
    return -0.5 * float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))


def _fragile(cert):
    """A certificate whose rate lies between what L and what fl32(L) prove with its P.

    ``2 fl32(L) - L`` rounds to the same ``fl32(L)`` (it is as close to it as ``L``) and,
    to first order, moves the best rate the other way; the source is whichever of the two
    proves the higher rate, so that rounding always loses.
    """
    sys, P, L = cert.system, np.asarray(cert.P), np.asarray(cert.L)
    L32 = L.astype(np.float32).astype(float)
    mirror = 2.0 * L32 - L
    assert np.array_equal(mirror.astype(np.float32).astype(float), L32)
    better = (lambda x, y: x < y) if sys.discrete else (lambda x, y: x > y)
    src = L if better(_best_rate(sys, P, L), _best_rate(sys, P, mirror)) else mirror
    r_src, r32 = _best_rate(sys, P, src), _best_rate(sys, P, L32)
    assert better(r_src, r32)
    return dataclasses.replace(cert, L=frozen(src), decay_rate=0.5 * (r_src + r32))


# ----------------------------------------------------------------------------- C
def _compile_and_print(tmp_path, header, name, n, p):
    if CC is None:
        pytest.skip("no C compiler (cc or gcc) on PATH")
    (tmp_path / "gain.h").write_text(header, encoding="utf-8")
    macro = name.upper()
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "gain.h"\n'
        "int main(void) {\n"
        f"    int i, j;\n    printf(\"%d %d\\n\", {macro}_N, {macro}_P);\n"
        f"    for (i = 0; i < {macro}_N; ++i)\n"
        f"        for (j = 0; j < {macro}_P; ++j)\n"
        f"            printf(\"%a\\n\", (double){name}_L[i][j]);\n"
        "    return 0;\n}\n", encoding="utf-8")
    exe = tmp_path / "main"
    subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-o", str(exe),
                    str(tmp_path / "main.c")], check=True, capture_output=True, timeout=60)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True, timeout=30).stdout
    lines = out.split()
    assert (int(lines[0]), int(lines[1])) == (n, p)
    return np.array([float.fromhex(x) for x in lines[2:]]).reshape(n, p)


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_c_header_compiles_and_reproduces_the_gain(sins_cert, dtype, tmp_path):
    header = export_gain(sins_cert, fmt="c", dtype=dtype, name="ins_obs", problem="sins16")
    assert ("static const float ins_obs_L" if dtype == "float32"
            else "static const double ins_obs_L") in header
    assert "#ifndef INS_OBS_H" in header and "continuous time" in header
    assert "/* 4: dV_x */" in header and "0: y_dV_x" in header
    assert sins_cert.system.fingerprint() in header
    printed = _compile_and_print(tmp_path, header, "ins_obs", 16, 6)
    expected = np.asarray(sins_cert.L).astype(dtype).astype(float)
    assert np.array_equal(_bits(printed, "float64"), _bits(expected, "float64"))


def test_c_header_discrete_time_defines_the_sample_time(tmp_path):
    cert = _planted_cert(0.1)
    header = export_gain(cert, fmt="c")
    assert "#define OBSCERT_OBSERVER_DT 0.1\n" in header and "predictor form" in header
    printed = _compile_and_print(tmp_path, header, "obscert_observer", 6, 2)
    assert np.array_equal(printed, np.asarray(cert.L).astype(np.float32).astype(float))


def test_comment_breaking_names_are_neutralised(tmp_path):
    pl = planted_system(4, [-0.5], p=1, rng=np.random.default_rng(2))
    s = oc.LinearSystem(pl.system.A, pl.system.C, state_names=["a*/b", "x1", "x2", "x3"],
                        output_names=["y*/"])
    header = export_gain(oc.certify_detectability(s), fmt="c", problem="evil */ name")
    assert header.count("*/") == header.count("/*")
    printed = _compile_and_print(tmp_path, header, "obscert_observer", 4, 1)
    assert printed.shape == (4, 1)


# ----------------------------------------------------------------------------- refusal
@pytest.mark.parametrize("dt", [None, 0.1], ids=["continuous", "discrete"])
def test_rounding_that_breaks_the_certificate_is_refused_unless_forced(dt, tmp_path):
    bad = _fragile(_planted_cert(dt))
    assert bad.verify()  # valid as stored in binary64
    with pytest.raises(ExportError, match="breaks the certificate") as info:
        export_gain(bad, fmt="c")
    chk = info.value.check
    assert chk.ok_before and not chk.ok_after and "not proven" in chk.reason
    s = bad.system
    assert not verify_lyapunov(s.A, s.C, bad.P, chk.L_rounded, decay_rate=bad.decay_rate, dt=s.dt)
    header = export_gain(bad, fmt="c", force=True)
    assert "WARNING: FORCED EXPORT" in header and "does NOT pass" in header
    doc = load_exported_json(export_gain(bad, fmt="json", force=True))
    assert doc["forced"] and not doc["rounding_check"]["ok_after"]
    # binary64 keeps the gain as certified
    assert "WARNING" not in export_gain(bad, fmt="c", dtype="float64")
    if CC is not None:
        printed = _compile_and_print(tmp_path, header, "obscert_observer", 6, 2)
        assert np.array_equal(printed, chk.L_rounded)
