"""What a user gets on a busy machine: the default certificate with a competing CPU-bound job.

A user's machine runs other work.  A library whose dense kernels start one BLAS thread per
core then oversubscribes the cores, and every BLAS call waits for a descheduled thread: on a
2-core machine the default certificate of a 100-state model took 44 s instead of 0.3 s
beside one busy process.  obscert runs its kernels with one BLAS thread by default
(:mod:`obscert.entry`), so a competing job costs at most the share of a core.

:func:`contention_rows` times the default :func:`obscert.certify_detectability` (no thread
setting of its own: exactly the call a user makes) on planted models, alternately quiet and
beside a CPU-bound process (a Python busy loop started for each loaded call and stopped
after it), and reports the median of the per-round ratios loaded / quiet.  The target is
:data:`CONTENTION_TARGET` (at most 1.5x).
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..system import LinearSystem
from ..testing.planted import planted_system

__all__ = ["ContentionRow", "contention_rows", "contention_system", "CONTENTION_TARGET",
           "CONTENTION_SIZES"]

CONTENTION_TARGET = 1.5
"""Largest accepted median ratio (time beside a busy process) / (time on a quiet machine)."""
CONTENTION_SIZES = (60, 100)
"""Sizes of the planted models measured."""
_WARM_SECONDS = 0.2
"""The competing process runs this long before the loaded call starts (it is busy then)."""


@dataclass(frozen=True, eq=False)
class ContentionRow:
    """One model measured quiet and loaded.

    Attributes
    ----------
    system : str
        Key of the model (``"contention-n100"``).
    n, p : int
    description : str
    quiet, loaded : tuple of float
        Seconds of each call, quiet and beside the busy process (one pair per round).
    ratio : float
        Median over the rounds of ``loaded / quiet``.
    verdict : str
        The certificate's verdict (the same in every call).
    """

    system: str
    n: int
    p: int
    description: str
    quiet: tuple[float, ...]
    loaded: tuple[float, ...]
    ratio: float
    verdict: str

    @property
    def met(self) -> bool:
        """``ratio <= CONTENTION_TARGET``."""
        return self.ratio <= CONTENTION_TARGET

    def to_dict(self) -> dict[str, object]:
        return {"system": self.system, "n": self.n, "p": self.p, "description": self.description,
                "quiet": list(self.quiet), "loaded": list(self.loaded), "ratio": self.ratio,
                "verdict": self.verdict, "target": CONTENTION_TARGET, "met": self.met}


def contention_system(n: int, seed: int) -> tuple[LinearSystem, str]:
    """Planted detectable model: ``n`` states, ``n // 3`` outputs, 4 stable unobservable
    eigenvalues in ``[-2, -0.5]`` (``n - 4`` observable), generator seeded with ``seed + n``."""
    rng = np.random.default_rng(seed + n)
    p = max(1, n // 3)
    planted = planted_system(n, list(-rng.uniform(0.5, 2.0, size=4)), p=p, rng=rng)
    return planted.system, (f"planted, n = {n}, p = {p}, 4 stable unobservable eigenvalues, "
                            f"seed {seed + n}")


class _BusyProcess:
    """A CPU-bound Python process for the duration of a ``with`` block."""

    def __enter__(self) -> _BusyProcess:
        self.proc = subprocess.Popen([sys.executable, "-c", "while True:\n    pass"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(_WARM_SECONDS)
        return self

    def __exit__(self, *exc: object) -> None:
        self.proc.kill()
        self.proc.wait()


def _timed(fn: Callable[[], str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def contention_rows(sizes: tuple[int, ...] = CONTENTION_SIZES, *, rounds: int = 5, seed: int = 0,
                    progress: Callable[[str], None] | None = None) -> tuple[ContentionRow, ...]:
    """Time the default certificate quiet and beside a busy process, ``rounds`` pairs each.

    Parameters
    ----------
    sizes : tuple of int
        State dimensions of the planted models (:func:`contention_system`).
    rounds : int
        Pairs of calls (one quiet, one loaded, alternating) per model; one untimed call
        first.
    seed : int
        Seed offset of the planted models.
    progress : callable, optional
        Called with one line per model.
    """
    from ..certify.pipeline import certify_detectability

    rows = []
    for n in sizes:
        sys_, text = contention_system(n, seed)

        def call(s: LinearSystem = sys_) -> str:
            return str(certify_detectability(s).verdict)

        verdict = call()
        quiet, loaded = [], []
        for _ in range(rounds):
            tq, vq = _timed(call)
            with _BusyProcess():
                tl, vl = _timed(call)
            if not vq == vl == verdict:
                raise RuntimeError(f"internal error: the verdict of the {n}-state model changed "
                                   f"with the machine's load ({verdict}, {vq}, {vl})")
            quiet.append(tq)
            loaded.append(tl)
        ratio = statistics.median(lo / q for lo, q in zip(loaded, quiet))
        row = ContentionRow(f"contention-n{n}", n, sys_.p, text, tuple(quiet), tuple(loaded),
                            ratio, verdict)
        rows.append(row)
        if progress is not None:
            progress(f"{row.system:>16} default certificate: quiet {statistics.median(quiet):.3g} s, "
                     f"beside a busy process {statistics.median(loaded):.3g} s ({ratio:.3g}x)")
    return tuple(rows)
