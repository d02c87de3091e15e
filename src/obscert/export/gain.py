"""Observer gains for embedded filters: JSON and C header, re-verified after rounding.

:func:`export_gain` rounds a verified gain to the filter's number format
(``L_r = fl_dtype(L)``, round to nearest), re-checks the *same* certificate (same ``P``, same
rate, region or bound) for ``L_r`` on the original binary64 system without any solver
(:func:`obscert.export.rounding.check_rounding`), re-proves the gain's robustness radius
after rounding, and writes the JSON document or the C header.  A rounded gain that fails
the certificate, or whose proven radius is not above the data precision ``data_rtol``, is
refused (:class:`ExportError`) unless ``force=True``, and a forced export says so in its
header.  Both forms state the proven radius, rounded down.

Decimal values are the shortest strings that round back to the same number of the chosen
type (Steele-White/Dragon4 shortest round-trip), so a correctly rounding C compiler
reproduces ``L_r`` bit for bit; the JSON form also stores every value as ``float.hex``.

Module layout.  The rounding check is in :mod:`obscert.export.rounding`, the JSON document
and its reader in :mod:`obscert.export.json_document`, the C header in :mod:`obscert.export.c_header`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ..entry import entry_point
from .c_header import gain_c_text
from .json_document import gain_json_text
from .rounding import ExportError, check_rounding, gain_source, radius_refusal

__all__ = ["export_gain"]

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


@entry_point(models=())
def export_gain(design_or_certificate: Any, *, fmt: str = "json", path: str | Path | None = None,
                dtype: str = "float32", name: str = "obscert_observer",
                problem: str | None = None, force: bool = False,
                data_rtol: float | None = None) -> str:
    """Export a verified observer gain as JSON or as a C header, re-verified after rounding.

    Parameters
    ----------
    design_or_certificate : DetectabilityCertificate or ObserverDesign
        A "detectable" certificate or a "designed" observer.
    fmt : {"json", "c"}
    path : str or Path, optional
        When given, the text is also written there.
    dtype : {"float32", "float64"}
        Number format of the embedded filter; the gain is rounded to it (round to nearest)
        and the certificate re-checked (:func:`check_rounding`).
    name : str
        C identifier: the array is ``{name}_L``, the macros ``{NAME}_N``, ``{NAME}_P``,
        ``{NAME}_DT`` (upper case), the include guard ``{NAME}_H``.
    problem : str, optional
        Problem name for the provenance record.
    force : bool
        Export even when the rounded gain fails the certificate or its radius; the output
        then says so.
    data_rtol : float, optional
        The data precision the rounded gain's proven robustness radius must exceed; default
        the source's ``data_rtol`` (``Tolerances().data_rtol`` when it has none).

    Returns
    -------
    str
        The JSON or C text.

    Raises
    ------
    ExportError
        Unknown ``fmt`` or ``dtype``, a ``name`` that is not a C identifier, a source
        without a verified gain or whose certificate does not verify before rounding (also
        with ``force=True``), or (``force=False``) a rounded gain that fails the
        certificate or whose proven radius is not above ``data_rtol``; ``.check`` then
        holds the :class:`RoundingCheck`.
    """
    if fmt not in ("json", "c"):
        raise ExportError(f"fmt must be 'json' or 'c', found {fmt!r}")
    if not isinstance(name, str) or not _IDENT.match(name):
        raise ExportError(f"name must be a C identifier ([A-Za-z_][A-Za-z0-9_]*), found {name!r}")
    if not isinstance(force, bool):
        raise ExportError(f"force must be True or False, found {force!r}")
    chk = check_rounding(design_or_certificate, dtype, data_rtol=data_rtol)
    src = gain_source(design_or_certificate)
    if not chk.ok_before:
        raise ExportError(f"the source certificate itself does not verify: {chk.reason}", check=chk)
    if not chk.ok_after and not force:
        raise ExportError(
            f"rounding L to {dtype} breaks the certificate ({chk.what}): {chk.reason}; margin "
            f"before rounding {chk.margin_before:.3g}. Certify at a smaller rate, export as "
            "float64, or pass force=True to export anyway", check=chk)
    if not chk.radius_ok and not force:
        raise ExportError(radius_refusal(chk), check=chk)
    text = (gain_json_text if fmt == "json" else gain_c_text)(src, chk, name, problem, force)
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text
