"""Figures of an observability report: rank evidence, eigenvalue map, unobservable directions.

Three panels, each a picture of one part of :func:`obscert.structure.observability`:

(a) :func:`draw_staircase`: the singular values examined at every step of the orthogonal
    staircase, relative to the data scale ``max(||A_bal||, ||C_bal||)``, on a log axis with
    the rank threshold ``rank_rtol`` drawn as a line.  The rank is the number of values
    above the line (Van Dooren, IEEE TAC 26(1), 1981); a wide empty band around the line
    is a robust decision, values near it a fragile one.
(b) :func:`draw_eigenvalues`: the spectrum of A with the unobservable modes marked against
    the stability boundary: the imaginary axis in continuous time (symmetric-log axes, so
    INS spectra spanning 1e-7..10 stay readable; values inside the linear band around 0
    are numerically zero), the unit circle in discrete time.  Detectability is the
    question whether every unobservable mode is strictly on the stable side (Hautus test).
(c) :func:`draw_combinations`: a heat map of ``|coefficient|`` of the reduced unobservable
    directions (:class:`obscert.structure.named.Combination`) over the named states, on a
    log colour scale; blank cells are exact zeros.

Only the object-oriented matplotlib API is used, on a :class:`~matplotlib.figure.Figure`
with an Agg canvas: no pyplot, no display, no global figure registry.  Every ``plot_*``
function writes a PNG and returns its path.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.patches import Circle

__all__ = [
    "ZERO_FLOOR", "DPI",
    "draw_staircase", "draw_eigenvalues", "draw_combinations",
    "plot_staircase", "plot_eigenvalues", "plot_combinations", "plot_case",
    "draw_degree_of_observability", "draw_rank_growth", "plot_degree_of_observability",
    "plot_rank_growth", "state_style", "STATE_COLOURS", "STATE_STYLES", "LEGEND_ROWS",
]

SYMLOG_RTOL = 1e-12
"""Magnitudes below this fraction of the largest are rounding noise on the symlog axes."""

#: Relative singular values at or below this are drawn on the floor of the log axis
#: (exact zeros of structured models) with their own marker.
ZERO_FLOOR = 1e-20

#: Resolution of the written PNG files (dots per inch).
DPI = 90

_OBS, _STABLE, _NEAR, _UNSTABLE = "#1f77b4", "#2ca02c", "#ff7f0e", "#d62728"

#: Colours and line styles of the per-state curves: state ``j`` gets colour ``j % 10`` and
#: style ``j // 10`` (mod 4), so up to 40 states get distinct (colour, style) pairs.
STATE_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf")
STATE_STYLES = ("-", "--", ":", "-.")
#: Legend entries per column (outside the axes, right of the plot).
LEGEND_ROWS = 20


def state_style(j: int) -> tuple[str, str]:
    """``(colour, line style)`` of the curve of state ``j`` (:data:`STATE_COLOURS`)."""
    return (STATE_COLOURS[j % len(STATE_COLOURS)],
            STATE_STYLES[(j // len(STATE_COLOURS)) % len(STATE_STYLES)])


# --------------------------------------------------------------------------- panels
def draw_staircase(ax: Any, report: Any) -> None:
    """Panel (a): staircase singular values (relative to the data scale) per step.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    report : obscert.structure.ObservabilityReport
    """
    ev = report.rank_evidence
    scale = ev.scale if ev.scale > 0 else 1.0
    rtol = ev.threshold / scale if ev.scale > 0 else report.tol.rank_rtol
    lowest = rtol
    for k, step in enumerate(ev.steps, start=1):
        s = np.asarray(step.singular_values, dtype=float) / scale
        kept, dropped = s[: step.rank], s[step.rank:]
        zero = dropped <= ZERO_FLOOR
        x = k + (np.linspace(-0.12, 0.12, s.size) if s.size > 1 else np.zeros(s.size))
        ax.scatter(x[: step.rank], kept, color=_OBS, marker="o", s=22, zorder=3,
                   label="kept (nonzero)" if k == 1 else None)
        xd = x[step.rank:]
        ax.scatter(xd[~zero], dropped[~zero], color=_UNSTABLE, marker="x", s=26, zorder=3,
                   label="dropped (zero)" if k == 1 else None)
        ax.scatter(xd[zero], np.full(int(zero.sum()), ZERO_FLOOR), color=_UNSTABLE, marker="v",
                   s=22, zorder=3, label=f"exactly 0 (drawn at {ZERO_FLOOR:.0e})" if k == 1 else None)
        if dropped[~zero].size:
            lowest = min(lowest, float(dropped[~zero].min()))
        if zero.any():
            lowest = ZERO_FLOOR
    ax.axhline(rtol, color="k", linestyle="--", linewidth=1, label=f"threshold {rtol:.0e}")
    ax.set_yscale("log")
    ax.set_ylim(min(lowest, rtol) / 10.0, 10.0)
    ax.set_xlim(0.5, max(len(ev.steps), 1) + 0.5)
    ax.set_xticks(range(1, len(ev.steps) + 1))
    ax.set_xlabel("staircase step")
    ax.set_ylabel("singular value / scale")
    ax.set_title(f"(a) rank {report.rank} of {report.n}", fontsize=10)
    if not ev.steps:
        ax.text(0.5, 0.5, "no staircase step (no outputs)", transform=ax.transAxes, ha="center")
    ax.legend(fontsize=7, loc="center right")


def _linthresh(values: np.ndarray, margin: float) -> float:
    """Linear band of the symlog axes: a decade below the smallest significant magnitude."""
    mags = np.abs(values[np.isfinite(values)])
    floor = max(margin, SYMLOG_RTOL * float(mags.max(initial=0.0)))
    significant = mags[mags > floor]
    if significant.size == 0:
        return max(margin, SYMLOG_RTOL) if margin > 0 else 1.0
    return float(10.0 ** np.floor(np.log10(significant.min()) - 1.0))


def _mode_colour(label: str) -> str:
    return {"unobservable, stable": _STABLE, "unobservable, not stable": _UNSTABLE}.get(label, _NEAR)


def _mode_style(mode: Any) -> tuple[str, str, str]:
    if mode.observable:
        return _OBS, "o", "observable"
    if mode.stable is True:
        return _STABLE, "X", "unobservable, stable"
    if mode.stable is None:
        return _NEAR, "X", "unobservable, on the boundary (within the margin)"
    return _UNSTABLE, "X", "unobservable, not stable"


def draw_eigenvalues(ax: Any, report: Any) -> None:
    """Panel (b): eigenvalues of A, unobservable modes marked, stability boundary drawn.

    Continuous time: symmetric-log axes with the imaginary axis and the unstable half
    plane shaded; discrete time: linear axes with the unit circle.  Coinciding eigenvalues
    are annotated with their multiplicity.
    """
    modes = report.modes
    vals = np.array([complex(m.value) for m in modes], dtype=complex)
    seen: set[str] = set()
    groups: dict[tuple[float, float, str], int] = {}
    tol = report.stability_margin if report.stability_margin > 0 else SYMLOG_RTOL
    for m, z in zip(modes, vals):
        colour, marker, label = _mode_style(m)
        size = 70 if not m.observable else 30
        ax.scatter([z.real], [z.imag], color=colour, marker=marker, s=size, zorder=3,
                   label=None if label in seen else label, edgecolors="none")
        seen.add(label)
        key = (round(z.real / tol), round(z.imag / tol), label)
        groups[key] = groups.get(key, 0) + 1
    shown = 0
    for (re_k, im_k, label), count in sorted(groups.items()):
        if count > 1:
            # observable counts alternate above and below right of their point, so that
            # neighbours do not overlap; unobservable counts go below left
            offset = ((5, 5) if shown % 2 == 0 else (5, -11)) if label == "observable" else (-16, -12)
            shown += label == "observable"
            ax.annotate(f"x{count}", (re_k * tol, im_k * tol), textcoords="offset points",
                        xytext=offset, fontsize=7,
                        color=_OBS if label == "observable" else _mode_colour(label))
    if report.discrete:
        ax.add_patch(Circle((0.0, 0.0), 1.0, fill=False, color="k", linestyle="--",
                            linewidth=1, label="unit circle"))
        r = max(1.2, 1.1 * float(np.abs(vals).max(initial=0.0)))
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_aspect("equal")
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
    else:
        lin = _linthresh(np.concatenate([vals.real, vals.imag]), report.stability_margin)
        big = float(np.abs(np.concatenate([vals.real, vals.imag, [lin]])).max())
        lim = big * 3.0
        ax.axvspan(0.0, lim, color=_UNSTABLE, alpha=0.06, label="Re > 0 (unstable)")
        ax.axvline(0.0, color="k", linestyle="--", linewidth=1, label="imaginary axis")
        ax.set_xscale("symlog", linthresh=lin)
        ax.set_yscale("symlog", linthresh=lin)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_xlabel(f"Re lambda (symlog, linear below {lin:.0e})")
        ax.set_ylabel("Im lambda")
        ax.tick_params(labelsize=7)
    ax.set_title("(b) eigenvalues of A", fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)


def draw_combinations(ax: Any, report: Any, state_names: Sequence[str]) -> None:
    """Panel (c): ``|coefficient|`` of the reduced unobservable directions over named states.

    One row per direction (its pivot state has coefficient 1), one column per state; log
    colour scale, blank cells exact (or negligible, see
    :func:`obscert.structure.named.reduced_directions`) zeros.  An observable system has
    no direction: the panel says so.
    """
    names = list(state_names)
    combos = report.combinations
    ax.set_title("(c) unobservable directions |coefficient|", fontsize=10)
    if not combos:
        ax.text(0.5, 0.5, "observable:\nno unobservable direction", transform=ax.transAxes,
                ha="center", va="center", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        return
    M = np.zeros((len(combos), len(names)))
    for i, c in enumerate(combos):
        for name, value in c.coefficients:
            M[i, names.index(name)] = abs(value)
    nz = M[M > 0]
    vmax = float(nz.max())
    vmin = float(nz.min()) if nz.min() < vmax else vmax / 10.0
    image = ax.imshow(np.ma.masked_equal(M, 0.0), aspect="auto", cmap="viridis",
                      norm=LogNorm(vmin=vmin, vmax=vmax), interpolation="nearest")
    bar = ax.figure.colorbar(image, ax=ax, fraction=0.05, pad=0.02)
    bar.set_label("|coefficient| (log scale)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    ax.set_xlabel("state", fontsize=9)
    ax.set_ylabel("direction: pivot state", fontsize=9)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=90, fontsize=7)
    ax.set_yticks(range(len(combos)))
    ax.set_yticklabels([f"{i + 1}: {c.pivot}" for i, c in enumerate(combos)], fontsize=7)
    if len(names) <= 8:
        for (i, j), value in np.ndenumerate(M):
            if value > 0:
                ax.text(j, i, f"{value:.2g}", ha="center", va="center", fontsize=6,
                        color="w" if value < np.sqrt(vmin * vmax) else "k")


# --------------------------------------------------------------------------- files
def _figure(width: float, height: float, ncols: int) -> tuple[Figure, list[Any]]:
    """A figure with fixed margins (room for the rotated state names of panel (c)).

    A fixed layout instead of matplotlib's constrained layout halves the drawing time.
    """
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    fig.subplots_adjust(left=0.75 / width, right=1.0 - 0.75 / width, bottom=1.05 / height,
                        top=1.0 - 0.55 / height, wspace=0.4)
    return fig, list(axes)


def _save(fig: Figure, path: str | Path, title: str | None) -> Path:
    if title:
        fig.suptitle(title, fontsize=11)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png", dpi=DPI)
    return out


def plot_staircase(report: Any, path: str | Path, *, title: str | None = None) -> Path:
    """Write panel (a) alone to the PNG ``path``; returns the path."""
    fig, (ax,) = _figure(4.5, 3.6, 1)
    draw_staircase(ax, report)
    return _save(fig, path, title)


def plot_eigenvalues(report: Any, path: str | Path, *, title: str | None = None) -> Path:
    """Write panel (b) alone to the PNG ``path``; returns the path."""
    fig, (ax,) = _figure(4.5, 4.2, 1)
    draw_eigenvalues(ax, report)
    return _save(fig, path, title)


def plot_combinations(report: Any, state_names: Sequence[str], path: str | Path, *,
                      title: str | None = None) -> Path:
    """Write panel (c) alone to the PNG ``path``; returns the path."""
    fig, (ax,) = _figure(5.5, 3.6, 1)
    draw_combinations(ax, report, state_names)
    return _save(fig, path, title)


def plot_case(report: Any, state_names: Sequence[str], path: str | Path, *,
              title: str | None = None) -> Path:
    """Write the three panels (a), (b), (c) side by side to the PNG ``path``.

    Parameters
    ----------
    report : obscert.structure.ObservabilityReport
    state_names
        The system's state names (columns of panel (c)).
    path
        Output file; parent folders are created.
    title
        Figure title (e.g. the problem name).
    """
    fig, axes = _figure(14.0, 4.4, 3)
    draw_staircase(axes[0], report)
    draw_eigenvalues(axes[1], report)
    draw_combinations(axes[2], report, state_names)
    return _save(fig, path, title)


# --------------------------------------------------------------------------- flights
def draw_degree_of_observability(ax: Any, degree: Any) -> None:
    """Ratio of posterior to prior standard deviation of every state against time.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    degree : obscert.structure.DegreeOfObservability
        1: nothing learned about the state, 0: known (Ham and Brown 1983).
    """
    hist = np.asarray(degree.ratio_history)
    for j, name in enumerate(degree.states):
        colour, style = state_style(j)
        ax.plot(degree.times, hist[:, j], lw=1.2, color=colour, linestyle=style, label=name)
    ax.set_ylim(-0.02, 1.05)
    ax.set_xlabel("step" if degree.discrete else "time")
    ax.set_ylabel("posterior / prior std (prior propagated to t)")
    ax.grid(True, alpha=0.3)
    # outside the axes, on the right: the curves stay visible
    ax.legend(fontsize=6, ncol=1 + len(degree.states) // LEGEND_ROWS, loc="upper left",
              bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)


def draw_rank_growth(ax: Any, interval: Any) -> None:
    """Rank of the Gramian over ``[t0, t]`` against ``t`` (a step function).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    interval : obscert.structure.IntervalObservability
    """
    ax.step(interval.rank_times, interval.rank_growth, where="post", color=_OBS)
    ax.axhline(interval.n, color=_STABLE, lw=0.8, ls="--")
    ax.set_ylim(0, interval.n + 1)
    ax.set_xlabel("step" if interval.discrete else "time")
    ax.set_ylabel("rank over [t0, t]")
    ax.grid(True, alpha=0.3)


def plot_degree_of_observability(degree: Any, path: str | Path, *, interval: Any = None,
                                 title: str | None = None) -> Path:
    """Write the ratio-per-state panel (and the rank growth when ``interval`` is given)."""
    legend = 1.3 * (1 + len(degree.states) // LEGEND_ROWS)   # inches right of the axes
    if interval is None:
        width = 7.0 + legend
        fig, (ax,) = _figure(width, 4.2, 1)
        draw_degree_of_observability(ax, degree)
    else:
        width = 12.0 + legend
        fig, axes = _figure(width, 4.2, 2)
        draw_rank_growth(axes[0], interval)
        draw_degree_of_observability(axes[1], degree)
    fig.subplots_adjust(right=1.0 - (legend + 0.3) / width)
    return _save(fig, path, title)


def plot_rank_growth(interval: Any, path: str | Path, *, title: str | None = None) -> Path:
    """Write the rank-growth panel alone (a flight without degree-of-observability inputs)."""
    fig, (ax,) = _figure(6.0, 4.2, 1)
    draw_rank_growth(ax, interval)
    return _save(fig, path, title)
