"""``obscert bench scale``: the default certificate of large planted models, against a bare
SciPy Riccati solve, each run in a child process of its own.

For every case of :data:`SCALE_CASES` (:func:`~obscert.bench.systems.scale_bench_system`:
``n`` states, ``p`` outputs, a few or many stable unobservable modes, continuous or
discrete time, ill-scaled or not):

* a child process runs the default ``certify_detectability`` (robust route, the library's
  BLAS threads: one) and reports its time, its verdict and bracket, the phases it announced
  (:func:`obscert.entry.announce_phase`: stages with the work done so far, shown live on
  standard error) and its peak resident memory ``ru_maxrss``, the kernel's high-water mark
  of the whole process (the interpreter and its imports included; the mark after the imports
  and the model is stated beside it);
* another child times the baseline a user would write, with the BLAS threads SciPy starts
  in a fresh process (as in :mod:`obscert.bench.runner`: nothing is pinned): SciPy's
  ``solve_continuous_are(A', C', I, I)`` in continuous time, ``solve_discrete_are`` in
  discrete time; a baseline that raises is reported with the time it took to fail.

One heavy process at a time.  A case is met when the verdict is decided with a proven
positive lower end, and, where the case states them, the time is within its ratio of the
baseline and the peak below its memory limit.  ``--case KEY`` runs some cases only; their
rows replace the same keys of an existing ``scale.json`` in the output directory, so the
report can be completed case by case.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .machine import library_blas_note, machine_info
from .systems import BenchSystem, scale_bench_system

__all__ = ["ScaleCase", "ScaleRow", "SCALE_CASES", "run_scale", "render_scale_markdown",
           "child_main", "main"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class ScaleCase:
    """One model of the scale benchmark and what it must reach.

    Attributes
    ----------
    n, p, modes : int
        States, outputs, planted stable unobservable eigenvalues.
    dt : float or None
        Sample time (``None``: continuous time).
    spread : float
        Diagonal ill-scaling (1: none).
    seed : int
    target_ratio : float or None
        The certificate's time must be at most this multiple of the baseline's.
    memory_limit_mb : float or None
        Its peak resident memory must be below this (MiB).
    baseline : bool
        Whether the baseline Riccati solve is timed.
    """

    n: int
    p: int
    modes: int
    dt: float | None = None
    spread: float = 1.0
    seed: int = 1
    target_ratio: float | None = None
    memory_limit_mb: float | None = None
    baseline: bool = True

    def bench_system(self) -> BenchSystem:
        """The planted model (:func:`~obscert.bench.systems.scale_bench_system`)."""
        return scale_bench_system(self.n, self.p, self.modes, dt=self.dt, spread=self.spread,
                                  seed=self.seed)

    @property
    def key(self) -> str:
        """The system's key (``scale-n1000-p100-m4-ct``)."""
        return _key(self)


def _key(case: ScaleCase) -> str:
    kind = "ct" if case.dt is None else "dt"
    return (f"scale-n{case.n}-p{case.p}-m{case.modes}-{kind}"
            + (f"-s{case.spread:g}" if case.spread > 1 else ""))


SCALE_CASES: tuple[ScaleCase, ...] = (
    ScaleCase(1000, 100, 4, target_ratio=5.0, memory_limit_mb=4000.0),
    ScaleCase(1000, 2, 4, target_ratio=5.0, memory_limit_mb=4000.0),
    ScaleCase(1000, 333, 250, target_ratio=5.0, memory_limit_mb=4000.0),
    ScaleCase(1000, 100, 8, spread=1e4, target_ratio=5.0, memory_limit_mb=4000.0),
    ScaleCase(1000, 100, 4, dt=0.1, target_ratio=5.0, memory_limit_mb=4000.0),
    ScaleCase(2000, 200, 4, baseline=False),
)
"""The default cases: at 1,000 states, ``n / 10``, 2 and ``n / 3`` outputs (the last with
``n / 4`` unobservable modes), ill-scaled (spread ``1e4``) and discrete time, each within 5x
the baseline and 4 GB; at 2,000 states time and memory are stated (a bare CARE there takes
many minutes on its own and is not timed by default)."""


@dataclass(frozen=True)
class ScaleRow:
    """The measurements of one case (see the module docstring)."""

    key: str
    description: str
    case: dict[str, Any]
    seconds: float | None
    peak_mb: float | None
    start_mb: float | None
    verdict: str
    lower: float | None
    upper: float | None
    lower_method: str
    attempts: tuple[str, ...]
    phases: tuple[tuple[float, str], ...]
    baseline_name: str
    baseline_seconds: float | None
    baseline_error: str
    baseline_peak_mb: float | None
    error: str = ""
    commit: str = ""
    created: str = field(default_factory=lambda: _dt.datetime.now(_dt.UTC).isoformat(
        timespec="seconds"))

    @property
    def ratio(self) -> float | None:
        """Certificate time over baseline time (``None`` without both)."""
        if self.seconds is None or not self.baseline_seconds:
            return None
        return self.seconds / self.baseline_seconds

    @property
    def decided(self) -> bool:
        """A verdict with its bracket: detectable with ``lower > 0``, or not detectable."""
        if self.verdict == "detectable":
            return self.lower is not None and self.lower > 0
        return self.verdict == "not detectable"

    @property
    def met(self) -> bool | None:
        """Decided, within the case's ratio and memory limit (``None``: nothing to check)."""
        if self.error:
            return False
        ok = self.decided
        target, limit = self.case.get("target_ratio"), self.case.get("memory_limit_mb")
        if target is not None:
            ok = ok and self.ratio is not None and self.ratio <= target
        if limit is not None:
            ok = ok and self.peak_mb is not None and self.peak_mb < limit
        return ok

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["phases"] = [list(p) for p in self.phases]
        d.update(ratio=self.ratio, decided=self.decided, met=self.met)
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> ScaleRow:
        keep = {k: v for k, v in d.items() if k not in ("ratio", "decided", "met")}
        keep["attempts"] = tuple(keep["attempts"])
        keep["phases"] = tuple((float(t), str(s)) for t, s in keep["phases"])
        return ScaleRow(**keep)


# --------------------------------------------------------------------------- child side
def _peak_mb() -> float:
    """``ru_maxrss`` of this process in MiB (Linux reports KiB)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return float(peak) / (1024.0 * 1024.0 if sys.platform == "darwin" else 1024.0)


def _child_certify(case: ScaleCase) -> dict[str, Any]:
    from ..certify import certify_detectability
    from ..entry import phase_listener

    bs = case.bench_system()
    start_mb = _peak_mb()
    phases: list[tuple[float, str]] = []
    t0 = time.perf_counter()

    def listener(name: str) -> None:  # elapsed time is reported, never used
        phases.append((time.perf_counter() - t0, name))
        print(f"{phases[-1][0]:8.1f} s  {name}", file=sys.stderr, flush=True)

    with phase_listener(listener):
        cert = certify_detectability(bs.system)
    seconds = time.perf_counter() - t0
    dist = cert.distance
    return {"seconds": seconds, "peak_mb": _peak_mb(), "start_mb": start_mb,
            "verdict": str(cert.verdict),
            "lower": None if dist is None else float(dist.lower),
            "upper": None if dist is None else float(dist.upper),
            "lower_method": "" if dist is None else str(dist.lower_kind.value),
            "attempts": list(cert.solver.attempts), "phases": phases}


def _child_baseline(case: ScaleCase) -> dict[str, Any]:
    import numpy as np
    import scipy.linalg as sla

    s = case.bench_system().system
    A, C = np.asarray(s.A), np.asarray(s.C)
    n, p = A.shape[0], C.shape[0]
    solve = sla.solve_continuous_are if case.dt is None else sla.solve_discrete_are
    error = ""
    t0 = time.perf_counter()
    try:
        solve(A.T, C.T, np.eye(n), np.eye(p))
    except (np.linalg.LinAlgError, ValueError) as exc:
        error = f"{type(exc).__name__}: {exc}"
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "error": error, "peak_mb": _peak_mb()}


def child_main(kind: str, spec: str, out: str) -> int:
    """Entry of a child process: run ``kind`` (``certify`` or ``baseline``) on the case
    ``spec`` (JSON of a :class:`ScaleCase`) and write the JSON result to ``out``."""
    case = ScaleCase(**json.loads(spec))
    result = _child_certify(case) if kind == "certify" else _child_baseline(case)
    Path(out).write_text(json.dumps(result), encoding="utf-8")
    return 0


# --------------------------------------------------------------------------- parent side
def _run_child(kind: str, case: ScaleCase, progress: Progress) -> dict[str, Any]:
    """Run one child process; its standard error (the phases) is passed to ``progress``."""
    src = str(Path(__file__).resolve().parents[2])   # the directory that holds obscert/
    env = dict(os.environ)
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        cmd = [sys.executable, "-m", "obscert.bench.scale", "--child", kind,
               json.dumps(asdict(case)), str(out)]
        tail: list[str] = []
        with subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                              text=True, env=env) as proc:
            assert proc.stderr is not None
            for line in proc.stderr:
                line = line.rstrip("\n")
                tail = (tail + [line])[-20:]
                progress(f"  {kind}: {line}")
            code = proc.wait()
        if code != 0 or not out.exists():
            return {"error": f"child process exited with {code}: " + " | ".join(tail[-5:])}
        result: dict[str, Any] = json.loads(out.read_text(encoding="utf-8"))
        return result


def _commit() -> str:
    """The source tree's git commit (with ``+changes`` when it differs from it), or ``""``
    when the package is not imported from a repository's ``src/`` (an installed copy: its
    source commit is not known, and a repository around the environment is not it)."""
    package = Path(__file__).resolve().parents[1]
    root = package.parents[1]   # the repository, if the package is its src/obscert
    if not (root / ".git").exists() or (root / "src" / "obscert").resolve() != package:
        return ""
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "src"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""
    return head + ("+changes" if dirty else "")


def run_case(case: ScaleCase, progress: Progress = lambda _: None) -> ScaleRow:
    """Measure one case (the certificate, then the baseline), each in a child process."""
    bs = case.bench_system()
    commit = _commit()  # the tree the children import, as they start
    progress(f"{bs.key}: {bs.description}")
    cert = _run_child("certify", case, progress)
    base: dict[str, Any] = {}
    if case.baseline:
        base = _run_child("baseline", case, progress)
    name = ("scipy solve_continuous_are" if case.dt is None else "scipy solve_discrete_are") \
        if case.baseline else "not timed"
    row = ScaleRow(bs.key, bs.description, asdict(case), cert.get("seconds"),
                   cert.get("peak_mb"), cert.get("start_mb"), cert.get("verdict", "error"),
                   cert.get("lower"), cert.get("upper"), cert.get("lower_method", ""),
                   tuple(cert.get("attempts", ())),
                   tuple((float(t), str(s)) for t, s in cert.get("phases", ())),
                   name, base.get("seconds"), base.get("error", ""), base.get("peak_mb"),
                   cert.get("error", ""), commit)
    progress(f"{bs.key}: {row.verdict}, {_num(row.seconds)} s, baseline "
             f"{_num(row.baseline_seconds)} s, peak {_num(row.peak_mb)} MB, met: {row.met}")
    return row


def run_scale(cases: Sequence[ScaleCase] = SCALE_CASES, out_dir: str | Path = "reports", *,
              progress: Progress = lambda _: None, merge: bool = True) -> tuple[Path, Path]:
    """Run ``cases`` one after the other and write ``scale.md`` and ``scale.json`` in
    ``out_dir``; with ``merge``, rows of other keys already in ``scale.json`` are kept."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / "scale.json", out / "scale.md"
    rows: dict[str, ScaleRow] = {}
    machine = machine_info()
    if merge and json_path.exists():
        old = json.loads(json_path.read_text(encoding="utf-8"))
        rows = {r["key"]: ScaleRow.from_dict(r) for r in old.get("rows", [])}
    machine["load_average_start"] = machine.pop("load_average")
    for case in cases:
        row = run_case(case, progress)
        rows[row.key] = row
        doc = {"machine": machine, "blas_threads": library_blas_note(),
               "rows": [r.to_dict() for r in _ordered(rows)]}
        json_path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    machine["load_average_end"] = machine_info()["load_average"]
    doc = {"machine": machine, "blas_threads": library_blas_note(),
           "rows": [r.to_dict() for r in _ordered(rows)]}
    json_path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    md_path.write_text(render_scale_markdown(doc), encoding="utf-8")
    return md_path, json_path


def _ordered(rows: dict[str, ScaleRow]) -> list[ScaleRow]:
    order = {_key(c): i for i, c in enumerate(SCALE_CASES)}
    return sorted(rows.values(), key=lambda r: (order.get(r.key, len(order)), r.key))


# --------------------------------------------------------------------------- report
def _num(x: float | None, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def render_scale_markdown(doc: dict[str, Any]) -> str:
    """The Markdown report of a :func:`run_scale` document."""
    m = doc["machine"]
    rows = [ScaleRow.from_dict(r) for r in doc["rows"]]
    lines = ["# obscert scale benchmark", "",
             "The default `certify_detectability` (robust route) on large planted models, each "
             "in a child process of its own, against a bare SciPy Riccati solve in a fresh "
             "process with the BLAS threads SciPy starts there, nothing pinned "
             "(`solve_continuous_are(A', C', I, I)`; `solve_discrete_are` in discrete "
             "time). Peak memory is the child's `ru_maxrss` (the whole process: interpreter "
             "and imports included; the mark after the imports and the model is in "
             "parentheses). One case runs at a time.", "",
             f"Machine: {m.get('processor')}, {m.get('cpu_count')} CPUs, Python "
             f"{m.get('python')}, numpy {m['versions'].get('numpy')}, scipy "
             f"{m['versions'].get('scipy')}; BLAS threads: {doc.get('blas_threads')}; load "
             f"average at the start {_loads(m.get('load_average_start'))}, at the end "
             f"{_loads(m.get('load_average_end'))}.", "",
             "| n | p | modes | time | spread | certify (s) | baseline (s) | ratio | peak MB | "
             "verdict | bracket [lower, upper] | lower end by | target | met |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r.case
        base = _num(r.baseline_seconds) + (" (failed)" if r.baseline_error else "") \
            if r.baseline_seconds is not None else "not timed"
        target = []
        if c.get("target_ratio") is not None:
            target.append(f"<= {c['target_ratio']:g}x")
        if c.get("memory_limit_mb") is not None:
            target.append(f"< {c['memory_limit_mb'] / 1000:g} GB")
        bracket = (f"[{r.lower:.2g}, {r.upper:.2g}]" if r.lower is not None and r.upper is not None
                   else "-")
        met = {True: "yes", False: "NO", None: "-"}[r.met]
        lines.append(
            f"| {c['n']} | {c['p']} | {c['modes']} | {'CT' if c.get('dt') is None else 'DT'} | "
            f"{c.get('spread', 1.0):g} | {_num(r.seconds)} | {base} | "
            f"{_num(r.ratio, 2) + 'x' if r.ratio is not None else '-'} | "
            f"{_num(r.peak_mb, 4)} ({_num(r.start_mb, 3)}) | {r.verdict} | {bracket} | "
            f"{r.lower_method or '-'} | {', '.join(target) or 'time and memory stated'} | "
            f"{met} |")
    lines += ["", "Systems (and the source commit each was measured on):", ""]
    lines += [f"- `{r.key}`: {r.description}" + (f" (commit {r.commit})" if r.commit else "")
              for r in rows]
    failed = [r for r in rows if r.baseline_error]
    if failed:
        lines += ["", "Baselines that raised (their time is the time to the failure):", ""]
        lines += [f"- `{r.key}`: {r.baseline_error}" for r in failed]
    missing = [_key(c) for c in SCALE_CASES if _key(c) not in {r.key for r in rows}]
    if missing:
        lines += ["", "Cases of the benchmark not measured in this report (run them with "
                  "`obscert bench scale --case KEY`): " + ", ".join(f"`{k}`" for k in missing)
                  + "."]
    errors = [r for r in rows if r.error]
    if errors:
        lines += ["", "Cases that did not finish:", ""] + [f"- `{r.key}`: {r.error}" for r in errors]
    big = max(rows, key=lambda r: r.case["n"], default=None)
    if big is not None and big.phases:
        lines += ["", f"Progress shown while `{big.key}` ran (the phases it announced on "
                  "standard error, with the seconds elapsed):", "", "```"]
        lines += [f"{t:8.0f} s  {s}" for t, s in big.phases]
        lines += ["```"]
    lines += ["", "Attempts of each certificate:", ""]
    lines += [f"- `{r.key}`: " + "; ".join(_short(a) for a in r.attempts) for r in rows]
    return "\n".join(lines) + "\n"


def _short(attempt: str, width: int = 120) -> str:
    return attempt if len(attempt) <= width else attempt[:width - 3] + "..."


def _loads(load: list[float] | None) -> str:
    return ", ".join(f"{x:.2f}" for x in load) if load else "n/a"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m obscert.bench.scale [--case KEY ...] [-o DIR]`` (and the child entry)."""
    parser = argparse.ArgumentParser(prog="python -m obscert.bench.scale",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--child", nargs=3, metavar=("KIND", "SPEC", "OUT"), help=argparse.SUPPRESS)
    parser.add_argument("--case", action="append", default=None, metavar="KEY",
                        help="run this case only (repeatable); default: every case")
    parser.add_argument("-o", "--out-dir", default="reports", help="output directory")
    args = parser.parse_args(argv)
    if args.child:
        return child_main(*args.child)
    cases = select_cases(args.case)
    md, js = run_scale(cases, args.out_dir, progress=lambda s: print(s, file=sys.stderr, flush=True))
    print(f"wrote {md} and {js}")
    return 0


def select_cases(keys: Sequence[str] | None) -> tuple[ScaleCase, ...]:
    """The cases of :data:`SCALE_CASES` whose key is in ``keys`` (every case for ``None``).

    Raises
    ------
    ValueError
        For a key that names no case (the known keys are listed).
    """
    if not keys:
        return SCALE_CASES
    known = {_key(c): c for c in SCALE_CASES}
    bad = [k for k in keys if k not in known]
    if bad:
        raise ValueError(f"unknown scale case(s) {', '.join(bad)}; expected one of "
                         f"{', '.join(known)}")
    return tuple(known[k] for k in keys)


if __name__ == "__main__":
    raise SystemExit(main())
