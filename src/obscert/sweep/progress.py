"""The progress bar of the command line (sweeps, ``check``, ``report``), drawn by :mod:`tqdm`.

One look everywhere: ``[####........] 12/40 label 3.2it/s eta 00:09`` on standard error,
only on a terminal (tests use a stream whose ``isatty()`` is true) and never with
``--quiet``.  tqdm throttles redraws (``mininterval``) and clears the line when done;
its monitor thread is off (workers may be forked while a bar is open).
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

__all__ = ["progress_bar"]

_FORMAT = "[{bar:20}] {n_fmt}/{total_fmt} {desc} {rate_fmt} eta {remaining}"


def progress_bar(total: int, *, enabled: bool = True, stream: TextIO | None = None,
                 unit: str = "it", min_total: int = 2) -> Any:
    """A :class:`tqdm.tqdm` bar over ``total`` items on ``stream`` (default ``sys.stderr``).

    Disabled (every method a no-op) unless ``enabled``, ``total >= min_total`` and the
    stream is a terminal.
    """
    # tqdm ships no type information (no py.typed, no bundled stubs).
    from tqdm import tqdm as _tqdm  # type: ignore[import-untyped]

    class tqdm(_tqdm):
        monitor_interval = 0  # no monitor thread

    out = sys.stderr if stream is None else stream
    tty = bool(getattr(out, "isatty", lambda: False)())
    return tqdm(total=total, file=out, disable=not (enabled and tty and total >= min_total),
                bar_format=_FORMAT, ascii=".#", unit=unit, leave=False, dynamic_ncols=False,
                ncols=100, mininterval=0.2)
