"""``obscert bench``: timings of certification against the baselines a user would write.

For each benchmark system (:mod:`obscert.bench.cases`) every case is timed and compared,
in the same run, with a bare SciPy CARE solve and with the plain cvxpy + Clarabel SDP of
the same system.  Shared machines are noisy, so the report gives

* medians over ``repeats`` repetitions, each the mean of ``number`` back-to-back calls
  (``number`` chosen so a repetition lasts at least :data:`MIN_BATCH_SECONDS`, as
  ``timeit`` does); one untimed warm-up call precedes them, except that a case whose
  first call takes at least ``long_seconds`` is timed by that single call (repeat 1);
* ratios rather than seconds, and the machine they were measured on;
* BLAS threads as a user gets them: the benchmark pins nothing, the library's entry
  points run with one BLAS thread by default (:mod:`obscert.entry`; OpenBLAS threads
  spinning on a busy 2-core machine slowed a 32 x 32 triangular solve from 30 us to
  10 ms).  The bare SciPy baselines run with whatever BLAS threads the process has.

Targets (pass/fail from the same run, :data:`~obscert.bench.timing_targets.TARGETS`): the 16-state
model's robust certificate (the default ``certify_detectability``) in at most 50x the
time of a bare CARE solve and ``robust=False`` in at most 3x (both paired); ``n = 100``
robust certificate in at most 2 % of the plain SDP's time, and at every planted size no
slower than the plain SDP (a target over the grid: the largest ratio); ``robust=False``
on the few-modes models of 100, 200 and 300 states in at most 5x a bare CARE solve, with
the robust route's verdict (checked by the case); exact verification of the
16-state certificate under 50 ms and in at most 2x its rigorous-float verification
(paired); exact structure + certificate of the 100-state exactly structured block model
in at most 10x the float route (paired); decay and H2 designs of SLICOT's CD player
benchmark (n = 120) in at most 20x a bare CARE solve and its H-infinity design in at most
50x, and its cross-check (the LMI item skipped by its size-based estimate) in at most 10x
its default certificate (:data:`~obscert.bench.cases.DESIGN_CASES`); a 600 s flight of
ned15 analysed (interval
observability and degree of observability) in under 2 s (median).  Beside the timings,
the run records ``lower / upper`` of the distance bracket over planted families
(:func:`~obscert.bench.brackets.bracket_ratios`; targets: continuous time median >= 0.8
and worst >= 0.3, discrete time median >= 0.9, no wrong verdict).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import fnmatch
import json
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import ModelError
from .brackets import bracket_ratios
from .cases import (
    CASES,
    DESIGN_CASES,
    EXACT_BLOCK_CASES,
    FEW_MODES_CASES,
    FLIGHT_CASES,
    INTEGER_CASES,
    PARAMETRIC_CASES,
    SINS16_CASES,
    BenchmarkError,
    BenchSystem,
    Case,
    Unavailable,
    cd_player_bench_system,
    exact_block_bench_system,
    few_modes_bench_system,
    flight_bench_system,
    integer_bench_system,
    library_blas_note,
    machine_info,
    parametric_bench_system,
    planted_bench_system,
    sins16_bench_system,
    sins16_printed_bench_system,
    warm_up,
)
from .contention import CONTENTION_SIZES, CONTENTION_TARGET, ContentionRow, contention_rows
from .run_markdown import render_markdown
from .run_result import BenchResult, BenchRow, BenchTarget
from .timing_targets import TARGETS

__all__ = ["BenchRow", "BenchTarget", "BenchResult", "BenchmarkError", "run_benchmarks",
           "machine_info", "render_markdown", "main", "bracket_ratios", "FULL_SIZES",
           "MIN_BATCH_SECONDS"]

MAX_BATCH_CALLS = 1000
"""Most back-to-back calls in one timed repetition of a fast case."""

MIN_FIRST_CALL_SECONDS = 1e-7
"""Floor of a first call's measured time in the batch size (a fast call may read as zero)."""

FULL_SIZES = (8, 16, 32, 64, 100)
"""Planted-system sizes of the full run."""
EXACT_SIZES = (30, 60, 100)
"""Sizes of the exactly structured block models of the full run (none in a quick run)."""
FEW_MODES_SIZES = (100, 200, 300)
"""Sizes of the few-modes models (:func:`~obscert.bench.systems.few_modes_bench_system`)."""
FULL_REPEATS, QUICK_REPEATS = 7, 3
QUICK_SDP_MAX_N = 32
"""The quick run skips the SDP-sized cases (plain SDP, ``method='lmi'``) above this n."""
MIN_BATCH_SECONDS = 0.02
LONG_SECONDS = 2.0
SEED = 20240501


# --------------------------------------------------------------------------- timing
def _measure(fn: Callable[[], str], repeats: int, long_seconds: float
             ) -> tuple[tuple[float, ...], int, str]:
    """Per-call seconds of each repetition, calls per repetition, last outcome."""
    t0 = time.perf_counter()
    outcome = fn()
    first = time.perf_counter() - t0
    if first >= long_seconds:
        return (first,), 1, outcome
    number = 1 if first >= MIN_BATCH_SECONDS else min(
        MAX_BATCH_CALLS, math.ceil(MIN_BATCH_SECONDS / max(first, MIN_FIRST_CALL_SECONDS)))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            outcome = fn()
        times.append((time.perf_counter() - t0) / number)
    return tuple(times), number, outcome


def _run_case(case: Case, bs: BenchSystem, repeats: int, long_seconds: float) -> BenchRow:
    head: dict[str, Any] = dict(case=case.name, title=case.title, system=bs.key, n=bs.n, p=bs.system.p,
                baseline=case.baseline)
    try:
        fn = case.prepare(bs)
        times, number, outcome = _measure(fn, repeats, long_seconds)
    except Unavailable as exc:
        return BenchRow(available=False, outcome="not available", error=str(exc), **head)
    return BenchRow(available=True, outcome=outcome, repeats=len(times), number=number,
                    times=times, median_seconds=statistics.median(times), **head)


def _paired_ratio(case: Case, base: Case, bs: BenchSystem, rounds: int) -> tuple[float, int]:
    """Median over ``rounds`` of (time of ``case`` / time of ``base``), measured back to back.

    Each round times a batch of each case immediately one after the other, so a change of
    the machine's load between rounds affects both sides alike; the per-round ratios are
    then robust where two medians taken minutes apart are not.  Returns the median ratio
    and the number of rounds.
    """
    fn, fb = case.prepare(bs), base.prepare(bs)

    def batch_size(f: Callable[[], str]) -> int:
        t0 = time.perf_counter()
        f()
        first = time.perf_counter() - t0
        return 1 if first >= MIN_BATCH_SECONDS else min(
            MAX_BATCH_CALLS, math.ceil(MIN_BATCH_SECONDS / max(first, MIN_FIRST_CALL_SECONDS)))

    nf, nb = batch_size(fn), batch_size(fb)
    ratios = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(nf):
            fn()
        t1 = time.perf_counter()
        for _ in range(nb):
            fb()
        t2 = time.perf_counter()
        ratios.append(((t1 - t0) / nf) / ((t2 - t1) / nb))
    return statistics.median(ratios), rounds


def _ratio(x: float | None, base: float | None) -> float | None:
    return None if x is None or base is None or base <= 0 else x / base


def _with_ratios(rows: list[BenchRow]) -> list[BenchRow]:
    med = {(r.system, r.case): r.median_seconds for r in rows}

    def vs(r: BenchRow, case: str | None) -> float | None:
        return None if case is None else _ratio(r.median_seconds, med.get((r.system, case)))
    return [replace(r, ratio_care=vs(r, "scipy_care"), ratio_sdp=vs(r, "plain_sdp"),
                    ratio_baseline=vs(r, r.baseline)) for r in rows]


PAIRED_ROUNDS_PER_REPEAT = 5
"""Back-to-back rounds of a ratio target per repetition of the run."""

_BASE_OF = {"ratio_care": "scipy_care", "ratio_sdp": "plain_sdp"}


ALL_CASES = (CASES + SINS16_CASES + EXACT_BLOCK_CASES + INTEGER_CASES + FEW_MODES_CASES
             + FLIGHT_CASES + PARAMETRIC_CASES + DESIGN_CASES)


def _cases_of(bs: BenchSystem) -> tuple[Case, ...]:
    if bs.parametric is not None:
        return PARAMETRIC_CASES
    if bs.flight is not None:
        return FLIGHT_CASES
    if bs.key.startswith("exact-block-"):
        return EXACT_BLOCK_CASES
    if bs.key.startswith("integer-"):
        return INTEGER_CASES
    if bs.key == "cdplayer":
        return DESIGN_CASES
    if bs.key.startswith("fewmodes-"):
        return FEW_MODES_CASES
    return CASES + (SINS16_CASES if bs.key == "sins16" else ())


def _paired_targets(rows: list[BenchRow], systems: Sequence[BenchSystem], repeats: int,
                    long_seconds: float, say: Callable[[str], None]
                    ) -> dict[tuple[str, str], float]:
    """Back-to-back ratios for the ratio targets whose two cases are both fast enough.

    A baseline that takes ``long_seconds`` or more (the plain SDP at n = 100) was timed
    by single calls; its ratio of medians stands as it is.
    """
    by_name = {c.name: c for c in ALL_CASES}
    med = {(r.case, r.system): r.median_seconds for r in rows if r.available}
    out: dict[tuple[str, str], float] = {}
    concrete = [(case, b.key, quantity) for case, pattern, quantity, _t, _d in TARGETS
                for b in systems if fnmatch.fnmatchcase(b.key, pattern)]
    for case, system, quantity in dict.fromkeys(concrete):
        base = _BASE_OF.get(quantity) or (by_name[case].baseline
                                          if quantity == "ratio_baseline" else None)
        bs = next((b for b in systems if b.key == system), None)
        m_case = med.get((case, system))
        m_base = None if base is None else med.get((base, system))
        if base is None or bs is None or m_case is None or m_base is None:
            continue
        if max(m_case, m_base) >= long_seconds:
            continue
        ratio, rounds = _paired_ratio(by_name[case], by_name[base], bs,
                                      PAIRED_ROUNDS_PER_REPEAT * repeats)
        out[(case, system)] = ratio
        say(f"{system:>14} {case:<16} paired against {base}: {ratio:.3g}x ({rounds} rounds)")
    return out


def _targets(rows: list[BenchRow], paired: dict[tuple[str, str], float] | None = None
             ) -> tuple[list[BenchRow], tuple[BenchTarget, ...]]:
    """Fill the target rows; ``paired`` holds back-to-back ratios that replace the ratio of
    medians for the ``(case, system)`` they were measured for."""
    targets = []
    rows = list(rows)
    paired = paired or {}
    for case, system, quantity, threshold, text in TARGETS:
        if "*" in system:
            targets.append(_grid_target(rows, paired, case, system, quantity, threshold, text))
            continue
        idx = next((i for i, r in enumerate(rows) if r.case == case and r.system == system), None)
        value, how = _target_value(rows, idx, paired, quantity)
        met = None if value is None else bool(value <= threshold)
        if met and idx is not None and case in ("certify_auto", "certify_fast") \
                and "rigorous-float" not in rows[idx].outcome:
            met = False
        targets.append(BenchTarget(text, case, system, quantity, threshold, value, met,
                                   how if value is not None else ""))
        if idx is not None and not rows[idx].target:   # a row shows its first target
            rows[idx] = replace(rows[idx], target=_target_text(quantity, threshold), met=met)
    return rows, tuple(targets)


def _target_value(rows: list[BenchRow], idx: int | None, paired: dict[tuple[str, str], float],
                  quantity: str) -> tuple[float | None, str]:
    """The measured quantity of row ``idx`` (the paired ratio where there is one) and how."""
    value = None if idx is None else getattr(rows[idx], quantity)
    how = "median" if quantity == "median_seconds" else "ratio of medians"
    if idx is not None and value is not None and quantity != "median_seconds":
        key = (rows[idx].case, rows[idx].system)
        if key in paired:
            value, how = paired[key], "paired"
    return value, how


def _grid_target(rows: list[BenchRow], paired: dict[tuple[str, str], float], case: str,
                 pattern: str, quantity: str, threshold: float, text: str) -> BenchTarget:
    """A target over every system matching ``pattern``: the largest measured quantity.

    Met when measured on at least one system and at most ``threshold`` on each; ``how``
    names the systems, the worst one and how each value was measured."""
    found: list[tuple[str, float, str]] = []
    for i, r in enumerate(rows):
        if r.case == case and fnmatch.fnmatchcase(r.system, pattern):
            value, measured_how = _target_value(rows, i, paired, quantity)
            if value is not None:
                found.append((r.system, value, measured_how))
    if not found:
        return BenchTarget(text, case, pattern, quantity, threshold, None, None, "")
    worst = max(found, key=lambda t: t[1])
    hows = sorted({how for _, _, how in found})
    how = (f"largest over {len(found)} systems ({worst[0]}; "
           + ", ".join(f"{s_} {v:.3g}" for s_, v, _ in found) + f"; {' / '.join(hows)})")
    return BenchTarget(text, case, pattern, quantity, threshold, worst[1],
                       all(v <= threshold for _, v, _ in found), how)


def _target_text(quantity: str, threshold: float) -> str:
    if quantity == "median_seconds":
        return f"< {threshold:g} s" if threshold >= 1 else f"< {threshold * 1000.0:g} ms"
    if quantity == "ratio_baseline":
        return f"<= {threshold:g}x baseline"
    return f"<= {threshold:g}x {'CARE' if quantity == 'ratio_care' else 'plain SDP'}"


# --------------------------------------------------------------------------- entry point
def run_benchmarks(*, quick: bool = False, out_dir: str | Path = "reports",
                   progress: Callable[[str], None] | None = None,
                   sizes: Sequence[int] | None = None, repeats: int | None = None,
                   sdp_max_n: int | None = None, include_sins16: bool = True,
                   long_seconds: float = LONG_SECONDS,
                   seed: int = SEED, spread: float = 1.0,
                   exact_sizes: Sequence[int] | None = None, include_flight: bool = True,
                   include_brackets: bool | None = None,
                   include_integer: bool | None = None,
                   include_parametric: bool = True,
                   include_designs: bool | None = None,
                   include_contention: bool | None = None,
                   only: Sequence[str] | None = None) -> BenchResult:
    """Run the benchmark and write ``benchmarks.md`` and ``benchmarks.json`` to ``out_dir``.

    Parameters
    ----------
    quick
        Fewer repeats (3 instead of 7) and no SDP-sized case above ``n = 32``.
    out_dir
        Directory of the two report files (created if missing).
    progress
        Called with one line per finished case.
    sizes, repeats, sdp_max_n
        Planted sizes (default :data:`FULL_SIZES`), repetitions per case, and the largest
        ``n`` for the plain SDP and ``method='lmi'`` (default: all for the full run, 32 for
        quick); they override what ``quick`` chooses.
    include_sins16
        Also run the 16-state model (stable Markov rates, with its extra cases) and the
        paper's printed data (the common cases only).
    long_seconds
        A case whose first call takes at least this long is timed by that call alone.
    seed, spread
        Planted systems' seed offset and ill-scaling spread.
    exact_sizes
        Sizes of the exactly structured block models, timed with the exact route against
        the float one (default :data:`EXACT_SIZES`, none for quick).
    include_flight
        Also time the 600 s ned15 flight (:func:`~obscert.bench.systems.flight_bench_system`).
    include_brackets
        Also measure ``lower / upper`` of the distance bracket over planted families
        (:func:`~obscert.bench.brackets.bracket_ratios`; default yes, unless ``only``).
    include_integer
        Also time the 100-state integer block model's robust certificate against a bare
        CARE (:func:`~obscert.bench.systems.integer_bench_system`) and both routes on the
        few-modes models of :data:`FEW_MODES_SIZES` states
        (:func:`~obscert.bench.systems.few_modes_bench_system`); default: not for quick.
    include_parametric
        Also time the exact parametric locus (:func:`obscert.parametric_observability`)
        of the single channel and, unless quick, of the 16-state model with three rates.
    include_designs
        Also time the decay, H2 and H-infinity observer designs of the CD player benchmark
        (n = 120) against a bare CARE (:func:`~obscert.bench.systems.cd_player_bench_system`;
        default: not for quick).
    include_contention
        Also time the default certificate of the 60- and 100-state contention models quiet
        and beside a CPU-bound process (:mod:`obscert.bench.contention`; default: not for
        quick).
    only
        Run only the systems whose key matches one of these patterns
        (:func:`fnmatch.fnmatch`, e.g. ``["cdplayer", "fewmodes-*"]``) among those the
        other options select; the contention rows and the bracket ratios are then left out
        unless ``include_contention`` / ``include_brackets`` ask for them.  Targets on
        systems not run are "not measured".

    Returns
    -------
    BenchResult

    Raises
    ------
    BenchmarkError
        A certificate was not "detectable" or did not verify: the timing would be meaningless.
    """
    t_start = time.perf_counter()
    say = progress or (lambda _msg: None)
    sizes = tuple(FULL_SIZES if sizes is None else sizes)
    repeats = (QUICK_REPEATS if quick else FULL_REPEATS) if repeats is None else int(repeats)
    if sdp_max_n is None:
        sdp_max_n = QUICK_SDP_MAX_N if quick else max(sizes, default=0)
    if repeats < 1 or any(int(n) < 2 for n in sizes):
        raise ModelError(f"repeats must be >= 1 and every size >= 2, found repeats={repeats!r}, "
                         f"sizes={sizes!r}")
    systems = [planted_bench_system(int(n), seed=seed, spread=spread) for n in sizes]
    if include_sins16:
        systems += [sins16_bench_system(), sins16_printed_bench_system()]
    exact_sizes = (() if quick else EXACT_SIZES) if exact_sizes is None else tuple(exact_sizes)
    systems += [exact_block_bench_system(int(n), seed=seed) for n in exact_sizes]
    if (not quick) if include_integer is None else include_integer:
        systems += [integer_bench_system()] + [few_modes_bench_system(n) for n in FEW_MODES_SIZES]
    if (not quick) if include_designs is None else include_designs:
        systems.append(cd_player_bench_system())
    if include_flight:
        systems.append(flight_bench_system())
    if include_parametric:
        keys = ["parametric-single-channel"] + ([] if quick else ["parametric-sins16-rates3"])
        systems += [parametric_bench_system(k) for k in keys]
    if only is not None:
        patterns = [str(x) for x in only]
        systems = [b for b in systems if any(fnmatch.fnmatchcase(b.key, pat) for pat in patterns)]
        if not systems:
            raise ModelError(f"no benchmark system matches {patterns!r}")
        include_contention = bool(include_contention)
        include_brackets = bool(include_brackets)
    # BLAS threads: the library sets them per call; nothing is pinned here
    blas_note = library_blas_note()
    machine = machine_info()
    machine["blas_threads_during_run"] = blas_note
    warm_up(seed)
    rows: list[BenchRow] = []
    for bs in systems:
        for case in _cases_of(bs):
            if case.solver_heavy and bs.n > sdp_max_n:
                rows.append(BenchRow(case.name, case.title, bs.key, bs.n, bs.system.p, False,
                                     "skipped", f"n > sdp_max_n = {sdp_max_n}",
                                     baseline=case.baseline))
                continue
            row = _run_case(case, bs, repeats, long_seconds)
            rows.append(row)
            say(f"{bs.key:>14} {case.name:<16} " + (f"{row.median_seconds:.4g} s"
                if row.available else f"not available: {row.error}"))
    paired = _paired_targets(rows, systems, repeats, long_seconds, say)
    contention: tuple[ContentionRow, ...] = ()
    if (not quick) if include_contention is None else include_contention:
        contention = contention_rows(CONTENTION_SIZES, seed=seed, progress=say)
    brackets = bracket_ratios(seed) if include_brackets is not False else None
    if brackets is not None:
        say(f"bracket lower/upper over planted families: median "
            f"{brackets['all']['median']:.2g}, worst {brackets['all']['worst']:.2g}")
    machine["load_average_end"] = machine_info()["load_average"]
    rows, targets = _targets(_with_ratios(rows), paired)
    targets = targets + tuple(
        BenchTarget(f"{row.n}-state planted model (p = {row.p}), default certificate beside a "
                    f"CPU-bound process in <= {CONTENTION_TARGET:g}x its quiet time (paired)",
                    "certify_auto", row.system, "ratio_loaded_quiet", CONTENTION_TARGET,
                    row.ratio, row.met, "paired") for row in contention)
    config = {"quick": quick, "sizes": list(sizes), "repeats": repeats, "sdp_max_n": sdp_max_n,
              "include_sins16": include_sins16, "blas_threads": blas_note,
              "long_seconds": long_seconds, "min_batch_seconds": MIN_BATCH_SECONDS,
              "paired_rounds": PAIRED_ROUNDS_PER_REPEAT * repeats,
              "seed": seed, "spread": spread, "exact_sizes": list(exact_sizes),
              "include_flight": include_flight, "include_parametric": include_parametric,
              "bracket_ratios": brackets,
              "contention": [row.to_dict() for row in contention],
              "include_integer": any(bs.key.startswith("integer-") for bs in systems),
              "only": None if only is None else [str(x) for x in only],
              "include_designs": any(bs.key == "cdplayer" for bs in systems),
              "systems": {bs.key: bs.description for bs in systems},
              "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result = BenchResult(tuple(rows), targets, machine, config, time.perf_counter() - t_start,
                         out / "benchmarks.md", out / "benchmarks.json")
    result.json_path.write_text(json.dumps(result.to_dict(), indent=2) + "\n", encoding="utf-8")
    result.markdown_path.write_text(render_markdown(result), encoding="utf-8")
    return result


def _sizes(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"sizes must be comma-separated integers, found {text!r}") from exc


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m obscert.bench [--quick] [-o DIR]``; exit 0 when every target is met."""
    parser = argparse.ArgumentParser(prog="python -m obscert.bench",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no SDP above n = 32")
    parser.add_argument("-o", "--out-dir", default="reports", help="output directory")
    parser.add_argument("--sizes", type=_sizes, default=None, help="planted sizes, e.g. 8,16")
    parser.add_argument("--repeats", type=int, default=None, help="repetitions per case")
    parser.add_argument("--no-sins16", action="store_true", help="skip the 16-state model")
    parser.add_argument("--no-flight", action="store_true", help="skip the 600 s ned15 flight")
    parser.add_argument("--no-brackets", action="store_true",
                        help="skip the distance-bracket tightness over planted families")
    args = parser.parse_args(argv)
    res = run_benchmarks(quick=args.quick, out_dir=args.out_dir, progress=print,
                         sizes=args.sizes, repeats=args.repeats,
                         include_sins16=not args.no_sins16, include_flight=not args.no_flight,
                         include_brackets=not args.no_brackets)
    print(f"wrote {res.markdown_path} and {res.json_path} in {res.seconds:.1f} s")
    for t in res.targets:
        state = "met" if t.met else "NOT met" if t.met is False else "not measured"
        print(f"  [{state}] {t.description}")
    return 0 if res.all_targets_met else 1


if __name__ == "__main__":
    raise SystemExit(main())
