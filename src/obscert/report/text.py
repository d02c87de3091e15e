"""Text primitives of the reports: numbers, eigenvalues, parameters, state names, paths, tables.

Every function here is pure and deterministic (no timings, no machine state except
:func:`display_path`, which reads the current directory), so that a report regenerated
from the same problem files is byte-identical.
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..problems import Problem

__all__ = ["fmt", "fmt_eig", "fmt_eigs", "fmt_value", "params_text", "compress_names",
           "display_path", "command_line", "md_cell", "md_table", "md_anchor"]


# --------------------------------------------------------------------------- numbers
def fmt(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` significant digits (``%g`` style).

    Parameters
    ----------
    x : float
    digits : int, optional

    Returns
    -------
    str
    """
    return f"{x:.{digits}g}"


def fmt_eig(z: complex, margin: float) -> str:
    """An eigenvalue as text: ``"0"`` (exact), ``"~0"`` (within ``margin``), ``"+0.001"``.

    Parameters
    ----------
    z : complex
        The eigenvalue.
    margin : float
        Real and imaginary parts of at most this magnitude are shown as zero.

    Returns
    -------
    str
    """
    re_, im = (0.0 if abs(z.real) <= margin else z.real), (0.0 if abs(z.imag) <= margin else z.imag)
    if z == 0:
        return "0"
    if re_ == 0.0 and im == 0.0:
        return "~0"
    if im == 0.0:
        return f"{re_:+.3g}"
    return f"{re_:+.3g} {'+' if im > 0 else '-'} {abs(im):.3g}i"


def fmt_eigs(eigs: Iterable[complex], margin: float) -> str:
    """Eigenvalues as a comma-separated list; repeated texts as ``"0 (x3)"``.

    Parameters
    ----------
    eigs : iterable of complex
    margin : float
        As in :func:`fmt_eig`.

    Returns
    -------
    str
        Empty for no eigenvalues.
    """
    counts: dict[str, int] = {}
    for z in eigs:
        t = fmt_eig(complex(z), margin)
        counts[t] = counts.get(t, 0) + 1
    return ", ".join(t if c == 1 else f"{t} (x{c})" for t, c in counts.items())


def fmt_value(v: Any) -> str:
    """A builder parameter value: floats with 6 digits, tuples in parentheses, names joined by ``+``.

    Parameters
    ----------
    v : Any
        A scalar, a string, or a (nested) list or tuple of them.

    Returns
    -------
    str
    """
    if isinstance(v, (list, tuple)):
        if all(isinstance(x, str) for x in v):
            return "+".join(v)
        return "(" + ", ".join(fmt_value(x) for x in v) + ")"
    return fmt(v, 6) if isinstance(v, float) else str(v)


def params_text(problem: Problem) -> str:
    """The model parameters of a problem file as ``"k1 = v1, k2 = v2"``.

    Parameters
    ----------
    problem : obscert.problems.Problem

    Returns
    -------
    str
        The file's builder keywords, or a phrase for default parameters / explicit matrices.
    """
    if not problem.params:
        return f"the default parameters of {problem.builder}" if problem.builder else "the given matrices"
    return ", ".join(f"{k} = {fmt_value(v)}" for k, v in problem.params.items())


def compress_names(names: Sequence[str]) -> str:
    """Join state names, writing runs of three or more with a common stem as a range.

    ``dl1, dl2, dl3, dl4, dw_x`` becomes ``dl1-dl4, dw_x``.

    Parameters
    ----------
    names : sequence of str

    Returns
    -------
    str
    """
    out: list[str] = []
    i = 0
    while i < len(names):
        stem = re.sub(r"(\d+|_[xyz])$", "", names[i])
        j = i
        while j + 1 < len(names) and re.sub(r"(\d+|_[xyz])$", "", names[j + 1]) == stem:
            j += 1
        out.extend(names[i:j + 1] if j - i < 2 else [f"{names[i]}-{names[j]}"])
        i = j + 1
    return ", ".join(out)


# --------------------------------------------------------------------------- paths
def display_path(path: Path | None) -> str:
    """A path as the user types it: relative to the current directory when inside it,
    otherwise as given (POSIX separators).

    Parameters
    ----------
    path : Path or None

    Returns
    -------
    str
        ``""`` for ``None``; ``"."`` for the current directory itself.
    """
    if path is None:
        return ""
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return path.as_posix()


def command_line(inputs: Sequence[Path], out_dir: Path) -> str:
    """The ``obscert report`` command that regenerates a report, as typed in the current directory.

    Parameters
    ----------
    inputs : sequence of Path
        Problem folders or files, in order.
    out_dir : Path
        The output folder (shown with a trailing ``/``).

    Returns
    -------
    str
        Arguments shown by :func:`display_path` and quoted for a POSIX shell where needed.
    """
    args = [shlex.quote(display_path(p)) for p in inputs]
    out = display_path(out_dir).rstrip("/") or "/"
    return " ".join(["obscert report", *args, "-o", shlex.quote(out if out == "/" else out + "/")])


# --------------------------------------------------------------------------- Markdown
def md_cell(text: Any) -> str:
    """``text`` as one Markdown table cell (pipes escaped, on one line).

    Parameters
    ----------
    text : Any

    Returns
    -------
    str
    """
    return str(text).replace("|", "\\|").replace("\n", " ")


def md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    """A Markdown table as lines, followed by a blank line.

    Parameters
    ----------
    header : sequence of str
    rows : iterable of sequences
        One sequence of cells per row, as long as ``header``.

    Returns
    -------
    list of str
    """
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(md_cell(x) for x in r) + " |" for r in rows]
    return out + [""]


def md_anchor(name: str) -> str:
    """The anchor of the Markdown heading ``name`` (GitHub style, for plain names).

    Parameters
    ----------
    name : str

    Returns
    -------
    str
    """
    return re.sub(r"[^a-z0-9_-]", "", name.lower().replace(" ", "-"))
