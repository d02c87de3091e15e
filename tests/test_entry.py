"""The public entry points' wrapper (obscert.entry): BLAS threads and models as users have them."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import obscert as oc
from obscert import entry
from obscert.errors import ConfigurationError, ModelError

control = pytest.importorskip("control")


def blas_threads() -> list[int]:
    """Threads of every loaded BLAS (numpy's, SciPy's and any other OpenBLAS copy)."""
    return [int(i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas"]


@pytest.fixture
def two_threads(monkeypatch):
    """BLAS at two threads outside the call (so that one thread inside is the wrapper's)."""
    monkeypatch.delenv(entry.BLAS_THREADS_VARIABLE, raising=False)
    with threadpool_limits(limits=2, user_api="blas"):
        if max(blas_threads()) != 2:
            pytest.skip("this BLAS cannot run two threads here")
        yield blas_threads()


def _spy(monkeypatch, module, name, seen, *, fail=False):
    """Replace ``module.name`` (a kernel the entry point calls) by a recorder of the threads."""
    original = getattr(module, name)

    def kernel(*args, **kwargs):
        seen.append(blas_threads())
        if fail:
            raise RuntimeError("kernel failed")
        return original(*args, **kwargs)

    monkeypatch.setattr(module, name, kernel)


def test_certify_runs_its_kernels_with_one_blas_thread_and_restores(two_threads, monkeypatch):
    from obscert.certify import pipeline as detectability

    seen: list[list[int]] = []
    _spy(monkeypatch, detectability, "robust_verdict", seen)
    cert = oc.certify_detectability(oc.models.sins16())
    assert str(cert.verdict) == "detectable"
    assert seen and all(set(s) == {1} for s in seen)
    assert blas_threads() == two_threads


def test_the_previous_limit_is_restored_after_an_exception(two_threads, monkeypatch):
    from obscert.certify import pipeline as detectability

    seen: list[list[int]] = []
    _spy(monkeypatch, detectability, "robust_verdict", seen, fail=True)
    with pytest.raises(RuntimeError, match="kernel failed"):
        oc.certify_detectability(oc.models.sins16())
    assert seen == [[1] * len(seen[0])]
    assert blas_threads() == two_threads
    # and the next call limits again (the nesting count went back to zero)
    with entry.blas_thread_limit() as inside:
        assert inside == 1 and set(blas_threads()) == {1}
    assert blas_threads() == two_threads


def test_environment_variable_sets_the_threads(monkeypatch):
    from obscert.certify import pipeline as detectability

    seen: list[list[int]] = []
    _spy(monkeypatch, detectability, "robust_verdict", seen)
    monkeypatch.setenv(entry.BLAS_THREADS_VARIABLE, "2")
    with threadpool_limits(limits=1, user_api="blas"):
        oc.certify_detectability(oc.models.sins16())
        assert set(blas_threads()) == {1}
    assert seen and all(max(s) == 2 for s in seen)


def test_explicit_argument_wins_over_the_environment(monkeypatch):
    monkeypatch.setenv(entry.BLAS_THREADS_VARIABLE, "1")
    seen: list[list[int]] = []
    from obscert.certify import pipeline as detectability

    _spy(monkeypatch, detectability, "robust_verdict", seen)
    with threadpool_limits(limits=1, user_api="blas"):
        oc.certify_detectability(oc.models.sins16(), blas_threads=2)
    assert seen and all(max(s) == 2 for s in seen)


@pytest.mark.parametrize("text", ["abc", "0", "-3", "1.5"])
def test_a_bad_environment_variable_is_a_clear_error(monkeypatch, text):
    monkeypatch.setenv(entry.BLAS_THREADS_VARIABLE, text)
    with pytest.raises(ConfigurationError, match="OBSCERT_BLAS_THREADS"):
        oc.observability(oc.models.sins16())
    with pytest.raises(ConfigurationError, match="OBSCERT_BLAS_THREADS"):
        entry.blas_threads_setting()


def test_empty_environment_variable_means_the_default(monkeypatch):
    monkeypatch.setenv(entry.BLAS_THREADS_VARIABLE, " ")
    assert entry.blas_threads_setting() == entry.DEFAULT_BLAS_THREADS == 1


@pytest.mark.parametrize("bad", [0, -1, True, 1.0, "2"])
def test_a_bad_blas_threads_argument_is_refused(bad):
    with pytest.raises(ConfigurationError, match="blas_threads"):
        oc.certify_detectability(oc.models.sins16(), blas_threads=bad)


def test_nested_calls_neither_limit_again_nor_restore_early(two_threads, monkeypatch):
    from obscert.certify import pipeline as detectability

    after_inner: list[list[int]] = []
    original = detectability.robust_verdict

    def kernel(*args, **kwargs):
        oc.observability(args[0].system, blas_threads=2)   # nested: runs under the outer limit
        after_inner.append(blas_threads())
        return original(*args, **kwargs)

    monkeypatch.setattr(detectability, "robust_verdict", kernel)
    with entry.blas_thread_limit(1):
        oc.certify_detectability(oc.models.sins16(), blas_threads=2)
        assert set(blas_threads()) == {1}
    assert after_inner and set(after_inner[0]) == {1}
    assert blas_threads() == two_threads


def test_the_command_line_runs_with_one_thread_and_refuses_a_bad_variable(two_threads, monkeypatch,
                                                                         capsys, tmp_path):
    from obscert import cli
    from obscert.certify import pipeline as detectability

    seen: list[list[int]] = []
    _spy(monkeypatch, detectability, "robust_verdict", seen)
    path = tmp_path / "p.toml"
    path.write_text('[problem]\nname = "t"\n[model]\nbuilder = "sins16"\n', encoding="utf-8")
    assert cli.run(["certify", str(path), "--quiet"]) == 0
    assert seen and all(set(s) == {1} for s in seen)
    assert blas_threads() == two_threads
    monkeypatch.setenv(entry.BLAS_THREADS_VARIABLE, "abc")
    capsys.readouterr()
    assert cli.run(["certify", str(path)]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "OBSCERT_BLAS_THREADS" in err and len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------------- models
def _same_certificate(a, b) -> None:
    assert a.verdict == b.verdict
    assert a.system.fingerprint() == b.system.fingerprint()
    for name in ("P", "L"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None)
        if x is not None:
            assert np.array_equal(x, y)
    assert (a.distance.lower, a.distance.upper) == (b.distance.lower, b.distance.upper)


def test_state_space_and_pair_give_the_same_certificate_as_a_linear_system():
    sys = oc.models.sins16()
    ref = oc.certify_detectability(sys)
    ss = control.ss(np.array(sys.A), np.array(sys.B), np.array(sys.C), np.array(sys.D))
    from_ss = oc.certify_detectability(ss)
    _same_certificate(from_ss, ref)
    assert from_ss.system.state_names == tuple(ss.state_labels)      # python-control's x[i]
    pair = oc.certify_detectability((np.array(sys.A), np.array(sys.C)))
    assert pair.system.state_names[:2] == ("pair_x0", "pair_x1")
    ref_ac = oc.certify_detectability(oc.LinearSystem(sys.A, sys.C))
    _same_certificate(pair, ref_ac)
    assert pair.verdict == ref.verdict


def test_state_space_keeps_its_labels_and_time_domain():
    ss = control.ss([[0.5, 0.0], [0.1, 0.9]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]], 0.1,
                    states=["bias", "drift"], outputs=["fix"], inputs=["u"])
    rep = oc.observability(ss)
    assert rep.n == 2
    cert = oc.certify_detectability(ss)
    assert cert.system.state_names == ("bias", "drift") and cert.system.dt == 0.1


def test_other_entry_points_take_state_space_and_pairs():
    A = np.array([[0.0, 1.0], [0.0, -1.0]])
    C = np.array([[1.0, 0.0]])
    ss = control.ss(A, np.eye(2), C, np.zeros((1, 2)))
    kf = oc.kalman_filter(ss, np.eye(2), np.eye(1))
    kf_ref = oc.kalman_filter(oc.LinearSystem(A, C, B=np.eye(2)), np.eye(2), np.eye(1))
    assert np.array_equal(kf.L, kf_ref.L)
    des = oc.synthesize_observer((A, C), vertices=[(A, C)])
    assert str(des.verdict) == "designed"
    chk = oc.cross_check((A, C), h2=False)
    assert chk.consistent


def test_a_tuple_that_is_not_a_pair_is_refused_with_the_reason():
    A, B, C, D = np.eye(2) * -1.0, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1))
    with pytest.raises(ModelError, match=r"\(A, C\)"):
        oc.certify_detectability((A, B, C, D))
    with pytest.raises(ModelError, match="matrix C"):
        oc.observability((A, np.ones((1, 3))))


def test_a_state_space_without_sample_time_is_refused_naming_the_argument():
    ss = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True)
    with pytest.raises(ModelError, match="sys: .*dt=True"):
        oc.observability(ss)


def test_unknown_kinds_reach_the_function_unchanged():
    with pytest.raises(TypeError, match="expects a LinearSystem"):
        oc.certify_detectability(np.eye(2))


def test_entry_point_checks_the_names_it_converts():
    with pytest.raises(TypeError, match="no parameter 'model'"):
        entry.entry_point(models=("model",))(lambda sys: sys)


# --------------------------------------------------------------------------- phases, SIGTERM
def test_phases_reach_the_listener_only_inside_the_block():
    heard: list[str] = []
    with entry.phase_listener(heard.append):
        entry.announce_phase("structure")
    entry.announce_phase("ignored")
    assert heard == ["structure"]


def test_sigterm_raises_terminated_inside_the_block_only():
    import os
    import signal

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(entry.Terminated), entry.terminate_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):  # the handler runs between bytecodes
            pass
    assert signal.getsignal(signal.SIGTERM) is before
    assert issubclass(entry.Terminated, KeyboardInterrupt)


def test_every_public_function_is_an_entry_point():
    import inspect

    from obscert import cli

    public = [n for n in oc.__all__ if inspect.isfunction(getattr(oc, n))]
    assert len(public) >= 20
    missing = [n for n in public if not getattr(getattr(oc, n), "__obscert_entry_point__", False)]
    assert not missing, f"public functions without obscert.entry.entry_point: {missing}"
    assert getattr(cli.dispatch._dispatch, "__obscert_entry_point__", False)
