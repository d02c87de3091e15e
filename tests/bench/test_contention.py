"""The contention benchmark: the default certificate, quiet and beside a busy process."""

from __future__ import annotations

import json
import subprocess

import pytest

from obscert.bench import contention
from obscert.bench.contention import CONTENTION_TARGET, contention_rows, contention_system


@pytest.mark.slow
def test_rows_pair_quiet_and_loaded_calls_of_the_default_certificate(monkeypatch):
    started = []
    real = subprocess.Popen

    def spy(*args, **kw):
        proc = real(*args, **kw)
        started.append(proc)
        return proc

    monkeypatch.setattr(contention.subprocess, "Popen", spy)
    lines: list[str] = []
    [row] = contention_rows((12,), rounds=2, progress=lines.append)
    assert row.system == "contention-n12" and row.n == 12 and row.p == 4
    assert row.verdict == "detectable"
    assert len(row.quiet) == len(row.loaded) == 2 and min(row.quiet + row.loaded) > 0
    assert row.ratio > 0 and row.met == (row.ratio <= CONTENTION_TARGET)
    # one busy process per loaded call, each stopped afterwards
    assert len(started) == 2 and all(p.poll() is not None for p in started)
    d = json.loads(json.dumps(row.to_dict()))
    assert d["target"] == CONTENTION_TARGET and d["quiet"] == list(row.quiet)
    assert "contention-n12" in lines[0]


def test_the_models_are_planted_detectable_with_four_unobservable_modes():
    import obscert as oc

    sys_, text = contention_system(20, seed=0)
    rep = oc.observability(sys_)
    assert (sys_.n, sys_.p, rep.rank) == (20, 6, 16)
    assert "4 stable unobservable" in text


def test_a_verdict_that_changes_with_load_is_an_error(monkeypatch):
    verdicts = iter(["detectable", "detectable", "inconclusive"])

    class Fake:
        def __init__(self, v):
            self.verdict = v

    monkeypatch.setattr("obscert.certify.pipeline.certify_detectability", lambda s: Fake(next(verdicts)))
    with pytest.raises(RuntimeError, match="changed with the machine's load"):
        contention_rows((8,), rounds=1)
