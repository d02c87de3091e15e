"""``obscert bench reliability``: certify many planted systems and count what went wrong.

Each case (:mod:`obscert.bench.reliability_cases`) is certified with the default
:func:`obscert.certify_detectability` at the run's ``data_rtol`` and checked against its
planted truth:

* **wrong verdict**: "detectable" when ``truth_upper <= data_rtol`` or "not_detectable"
  when ``truth_lower > data_rtol``;
* **failed re-verification**: ``cert.verify()`` is False, or the JSON text of the
  certificate does not pass :func:`obscert.verify_certificate` on the system, for a
  verdict other than "inconclusive";
* **bracket**: ``lower > upper``, and a bracket that contradicts the truth bracket
  (``lower > truth_upper`` or ``upper < truth_lower``);
* **inconclusive** verdicts, and among them those whose truth bracket lies more than 10x
  away from ``data_rtol`` on either side;
* ``lower / upper`` over the detectable verdicts; every planted marginal mode must be
  "not_detectable" with a witness that verifies.

Solver faults (5 % of the cases) replace the LMI entry points that certification imports
(:data:`FAULT_TARGETS`) for the duration of that case only: the call raises
:class:`~obscert.errors.SolverError`, returns an inaccurate status with a slightly moved
``P``, or claims "solved" with a perturbed ``P``.  Faulted cases are certified twice: by the
default route (they count in every total) and with ``method="lmi"`` (the route the fault
reaches; reported on its own).

Cases run in a process pool; a case is a function of ``(seed, index)`` alone, so every
record names what reproduces it: ``make_case(seed, index, data_rtol)``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import importlib
import os
import secrets
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from ..entry import blas_threads_setting
from ..errors import ModelError, SolverError
from ..tolerances import Tolerances
from .cases import machine_info
from .reliability_cases import (
    FAMILY_SHARES,
    FAULT_KINDS,
    FAULT_SHARE,
    K_RANGE,
    MAX_SPREAD,
    SIZE_BUCKETS,
    ReliabilityCase,
    make_case,
)
from .reliability_report import notable_records, write_reliability
from .reliability_summary import summarise

__all__ = ["run_reliability", "run_case", "summarise", "inject_fault", "write_reliability",
           "notable_records", "FAULT_TARGETS", "DEFAULT_COUNT"]

INACCURATE_P_CHANGE = 1e-4
"""Relative change of ``P`` in half of the planted "inaccurate" solves (the solver's loose optimum)."""
TRUTH_RTOL = 1e-12
"""Relative slack of the comparison of a bracket with the true distance (the truth's own rounding)."""

DEFAULT_COUNT = 10_000
FAULT_TARGETS = (("obscert.lmi.detectability", "detectability_lmi"),)
"""``(module, function)`` of the LMI entry points certification calls (looked up at call
time by :mod:`obscert.certify.pipeline`, so replacing the module attribute reaches it)."""


def _tolerances(data_rtol: float | None) -> Tolerances:
    base = Tolerances()
    if data_rtol is None:
        return base
    if "data_rtol" in {f.name for f in dataclasses.fields(Tolerances)}:
        return base.with_(data_rtol=float(data_rtol))
    if float(data_rtol) != base.rank_rtol:
        raise ModelError("data_rtol other than rank_rtol needs Tolerances.data_rtol, which "
                         "this version of obscert does not have")
    return base


def data_rtol_of(tol: Tolerances) -> float:
    """``tol.data_rtol`` (``rank_rtol`` where the field does not exist)."""
    return float(getattr(tol, "data_rtol", tol.rank_rtol))


# --------------------------------------------------------------------------- faults
def _faulty(real: Callable[..., Any], kind: str, rng: np.random.Generator,
            hits: list[int]) -> Callable[..., Any]:
    from ..lmi.solver import SolveStatus

    def perturbed(P: Any, size: float) -> Any:
        if P is None:
            return None
        P = np.asarray(P)
        R = rng.standard_normal(P.shape)
        return P + size * float(np.linalg.norm(P, 2)) * (R + R.T) / 2

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        hits[0] += 1
        if kind == "raise":
            raise SolverError("injected fault: the LMI backend failed")
        sol = real(*args, **kwargs)
        if kind == "inaccurate":
            out = dataclasses.replace(sol.outcome, status=SolveStatus.INACCURATE,
                                      raw_status="AlmostSolved",
                                      message=SolveStatus.INACCURATE.value)
            P = perturbed(sol.P, INACCURATE_P_CHANGE) if rng.random() < 0.5 else sol.P
        else:  # "perturbed": claims solved, P moved by 1e-6 .. 1 of its norm
            out = dataclasses.replace(sol.outcome, status=SolveStatus.SOLVED, raw_status="Solved",
                                      message="")
            P = perturbed(sol.P, float(10.0 ** rng.uniform(-6.0, 0.0)))
        if P is not None and sol.Y is not None:
            Y = np.asarray(sol.Y)
            try:
                L = np.linalg.solve(P, Y)
            except np.linalg.LinAlgError:
                L = sol.L
            return dataclasses.replace(sol, outcome=out, P=P, L=L)
        return dataclasses.replace(sol, outcome=out, P=P)
    return wrapper


@contextlib.contextmanager
def inject_fault(kind: str | None, seed: int) -> Iterator[list[int]]:
    """Replace every :data:`FAULT_TARGETS` entry by a faulty one inside the block.

    Yields a one-element list counting the calls that reached a faulty entry point.
    ``kind=None`` changes nothing.

    Raises
    ------
    ModelError
        If ``kind`` is not one of :data:`FAULT_KINDS`.
    """
    hits = [0]
    if kind is None:
        yield hits
        return
    if kind not in FAULT_KINDS:
        raise ModelError(f"fault kind must be one of {FAULT_KINDS}, found {kind!r}")
    rng = np.random.default_rng(seed)
    saved = []
    try:
        for mod_name, attr in FAULT_TARGETS:
            mod = importlib.import_module(mod_name)
            real = getattr(mod, attr)
            saved.append((mod, attr, real))
            setattr(mod, attr, _faulty(real, kind, rng, hits))
        yield hits
    finally:
        for mod, attr, real in saved:
            setattr(mod, attr, real)


# --------------------------------------------------------------------------- one case
def _bracket(cert: Any, sys: Any, tol: Tolerances) -> tuple[Any, str]:
    dist = getattr(cert, "distance", None)
    if dist is not None and hasattr(dist, "lower"):
        return dist, "certificate"
    from ..distance.bracket import distance_to_non_detectability
    return distance_to_non_detectability(sys, tol), "distance_to_non_detectability"


def _certify_record(case: ReliabilityCase, tol: Tolerances, method: str, seed: int
                    ) -> dict[str, Any]:
    from ..certify.certificate import verify_certificate
    from ..certify.pipeline import certify_detectability

    rec: dict[str, Any] = {}
    t0 = time.perf_counter()
    with inject_fault(case.fault, seed) as hits:
        cert = certify_detectability(case.system, method=method, tol=tol)
        verdict = str(cert.verdict)
        rec["seconds_certify"] = time.perf_counter() - t0
        if method == "auto":
            dist, source = _bracket(cert, case.system, tol)
            rec.update(lower=float(dist.lower), upper=float(dist.upper), distance_source=source)
    rec.update(verdict=verdict, verification=cert.verification, fault_hits=hits[0],
               route=cert.solver.method, reason=cert.reason[:300])
    if verdict != "inconclusive":
        rec["verify_ok"] = bool(cert.verify())
        try:
            rec["json_ok"] = bool(verify_certificate(cert.to_json(), case.system).ok)
        except Exception as exc:  # noqa: BLE001 - a failed round trip is a finding
            rec["json_ok"] = False
            rec["json_error"] = f"{type(exc).__name__}: {exc}"
    rec["witness"] = cert.witness is not None
    rec["seconds"] = time.perf_counter() - t0
    return rec


def run_case(seed: int, index: int, data_rtol: float | None = None, max_n: int | None = None
             ) -> dict[str, Any]:
    """Build, certify and check case ``index`` of the run with ``seed``; a JSON-ready record.

    Exceptions inside certification are caught and recorded (``error``): they are findings.
    """
    tol = _tolerances(data_rtol)
    rtol = data_rtol_of(tol)
    t0 = time.perf_counter()
    case = make_case(seed, index, rtol, max_n=max_n)
    sys = case.system
    rec: dict[str, Any] = {
        "index": index, "family": case.family, "kind": case.kind, "k": case.k, "n": sys.n,
        "p": sys.p, "discrete": sys.discrete, "spread": case.spread, "kappa": case.kappa,
        "truth_lower": case.truth_lower, "truth_upper": case.truth_upper,
        "expected": case.expected(rtol), "marginal": case.marginal, "fault": case.fault,
        "seconds_build": time.perf_counter() - t0,
    }
    try:
        rec.update(_certify_record(case, tol, "auto", seed * 1_000_003 + index))
    except Exception as exc:  # noqa: BLE001 - any exception is a finding to report
        rec["error"] = f"{type(exc).__name__}: {exc}"
        rec["traceback"] = traceback.format_exc(limit=6)
    if case.fault is not None and "error" not in rec:
        try:
            lmi = _certify_record(case, tol, "lmi", seed * 1_000_003 + index + 1)
            rec["lmi"] = {k: lmi[k] for k in ("verdict", "verify_ok", "json_ok", "fault_hits",
                                              "seconds", "reason") if k in lmi}
        except Exception as exc:  # noqa: BLE001 - recorded apart from the default route
            rec["lmi"] = {"error": f"{type(exc).__name__}: {exc}",
                          "traceback": traceback.format_exc(limit=6)}
    return _judge(rec, rtol)


def _judge(rec: dict[str, Any], rtol: float) -> dict[str, Any]:
    v, exp = rec.get("verdict"), rec["expected"]
    rec["wrong"] = bool((v == "detectable" and exp == "not_detectable")
                        or (v == "not_detectable" and exp == "detectable"))
    rec["reverify_failed"] = bool(v not in (None, "inconclusive")
                                  and not (rec.get("verify_ok") and rec.get("json_ok")))
    lo, up = rec.get("lower"), rec.get("upper")
    rec["bracket_inverted"] = bool(lo is not None and up is not None and lo > up)
    rec["bracket_contradicts_truth"] = bool(
        lo is not None and up is not None
        and (lo > rec["truth_upper"] * (1 + TRUTH_RTOL) or up < rec["truth_lower"] * (1 - TRUTH_RTOL)))
    rec["far"] = bool(rec["truth_lower"] > 10 * rtol or rec["truth_upper"] < rtol / 10)
    lmi = rec.get("lmi")
    if lmi is not None:
        lv = lmi.get("verdict")
        lmi["wrong"] = bool((lv == "detectable" and exp == "not_detectable")
                            or (lv == "not_detectable" and exp == "detectable"))
        lmi["reverify_failed"] = bool(lv not in (None, "inconclusive")
                                      and not (lmi.get("verify_ok") and lmi.get("json_ok")))
    return rec


def _run_chunk(args: tuple[int, list[int], float | None, int | None]) -> list[dict[str, Any]]:
    seed, indices, data_rtol, max_n = args
    return [run_case(seed, i, data_rtol, max_n) for i in indices]


# --------------------------------------------------------------------------- entry point
def run_reliability(*, count: int = DEFAULT_COUNT, seed: int | None = None,
                    workers: int = 1, out_dir: str | Path | None = "reports",
                    data_rtol: float | None = None, max_n: int | None = None,
                    progress: Callable[[str], None] | None = None,
                    chunk: int = 10) -> dict[str, Any]:
    """Run ``count`` planted cases and write ``reliability.md`` and ``reliability.json``.

    Parameters
    ----------
    count
        Number of cases (default :data:`DEFAULT_COUNT`).
    seed
        Seed of the run; ``None`` draws a new one (printed and recorded).
    workers
        Processes (1: in this process); obscert's calls in each run with the library's
        BLAS threads (one by default, :mod:`obscert.entry`; nothing is pinned here).
    out_dir
        Directory of the two files; ``None`` writes nothing.
    data_rtol
        The data precision (default that of :class:`~obscert.tolerances.Tolerances`).
    max_n
        Clip the state dimension (small runs).
    progress
        Called with a line of progress text.
    chunk
        Cases per task handed to a worker.

    Returns
    -------
    dict
        ``config``, ``machine``, ``summary`` (:func:`summarise`) and ``records``.

    Raises
    ------
    ModelError
        If ``count < 1`` or ``workers < 1``.
    """
    if isinstance(count, bool) or int(count) < 1 or int(workers) < 1:
        raise ModelError(f"count and workers must be >= 1, found count={count!r}, "
                         f"workers={workers!r}")
    seed = int(secrets.randbits(32)) if seed is None else int(seed)
    say = progress or (lambda _m: None)
    tol = _tolerances(data_rtol)
    rtol = data_rtol_of(tol)
    say(f"reliability run: {count} cases, seed {seed}, data_rtol {rtol:g}, {workers} worker(s)")
    t0 = time.perf_counter()
    tasks = [(seed, list(range(i, min(i + chunk, count))), data_rtol, max_n)
             for i in range(0, count, chunk)]
    records: list[dict[str, Any]] = []
    step = max(1, count // 50)
    last = 0

    def collect(batch: list[dict[str, Any]]) -> None:
        nonlocal last
        records.extend(batch)
        if len(records) - last >= step or len(records) == count:
            last = len(records)
            bad = sum(r["wrong"] or r["reverify_failed"] or "error" in r for r in records)
            inc = sum(r.get("verdict") == "inconclusive" for r in records)
            say(f"  {len(records)}/{count} cases, {time.perf_counter() - t0:.0f} s, "
                f"{bad} wrong/failed/errors, {inc} inconclusive")
    if workers == 1:
        for t in tasks:
            collect(_run_chunk(t))
    else:
        with ProcessPoolExecutor(max_workers=int(workers)) as pool:
            for batch in pool.map(_run_chunk, tasks):
                collect(batch)
    records.sort(key=lambda r: r["index"])
    seconds = time.perf_counter() - t0
    config = {"count": count, "seed": seed, "data_rtol": rtol, "workers": int(workers),
              "blas_threads_per_worker": blas_threads_setting(),
              "max_n": max_n, "families": dict(FAMILY_SHARES),
              "size_buckets": [list(b) for b in SIZE_BUCKETS], "k_range": list(K_RANGE),
              "fault_share": FAULT_SHARE, "fault_kinds": list(FAULT_KINDS),
              "max_spread": MAX_SPREAD, "seconds": seconds,
              "cpus": os.cpu_count(),
              "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")}
    result = {"format": "obscert-reliability", "version": 1, "config": config,
              "machine": machine_info(), "summary": summarise(records, rtol),
              "records": records}
    if out_dir is not None:
        result["paths"] = write_reliability(result, out_dir)
    say(f"done in {seconds:.0f} s")
    return result
