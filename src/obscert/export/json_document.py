"""The JSON form of an exported observer gain, and its bit-exact reader.

The document (format :data:`EXPORT_FORMAT`, version :data:`EXPORT_VERSION`) holds the
rounded gain ``L_r`` and the certificate's ``P``, each entry twice: as ``float.hex`` and as
the shortest decimal string that rounds back to the same number of the chosen type
(``numpy.format_float_positional`` / ``format_float_scientific`` with ``unique=True``,
Steele-White/Dragon4 shortest round-trip; :func:`shortest_decimal`), with the system's names and
time domain, the provenance record (:func:`provenance_record`: problem, fingerprints, obscert
version, objective, certified rate or bound, verification mode) and the
:class:`~obscert.export.rounding.RoundingCheck`, and ``robustness_radius``: the relative
radius proven for the rounded gain, rounded down to 3 significant digits (no
platform-dependent digits), beside ``data_rtol`` and the source's proven upper bound of the
distance to non-detectability (rounded up).  :func:`load_exported_json` rebuilds
``L`` and ``P`` bit for bit and refuses a file whose decimal and hex values disagree.
"""

from __future__ import annotations

import json
import math
from importlib import metadata
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import parse_json_text
from ..entry import entry_point
from ..errors import ModelError
from .rounding import DTYPES, ExportError, GainSource, RoundingCheck

__all__ = ["load_exported_json", "EXPORT_FORMAT", "EXPORT_VERSION", "shortest_decimal",
           "obscert_version"]

POSITIONAL_RANGE = (1e-4, 1e9)
"""Magnitudes written as plain decimals (others in scientific notation), as NumPy's ``repr`` does."""

EXPORT_FORMAT = "obscert-observer-gain"
EXPORT_VERSION = 1


def shortest_decimal(x: float, dtype: str) -> str:
    """Shortest decimal that rounds back to ``x`` in ``dtype`` (``x`` is representable)."""
    v = np.float32(x) if dtype == "float32" else np.float64(x)
    if v == 0 or POSITIONAL_RANGE[0] <= abs(float(v)) < POSITIONAL_RANGE[1]:
        return np.format_float_positional(v, unique=True)
    return np.format_float_scientific(v, unique=True)



def obscert_version() -> str:
    """The installed obscert version (``"unknown"`` when not installed)."""
    try:
        return metadata.version("obscert")
    except metadata.PackageNotFoundError:
        return "unknown"


_version = obscert_version


def provenance_record(src: GainSource, problem: str | None) -> dict[str, Any]:
    """Where an exported gain comes from: problem, fingerprints, obscert version, objective, rate."""
    rate = src.rate
    systems = getattr(src.obj, "systems", (src.system,))
    return {"problem": problem, "system_fingerprint": src.system.fingerprint(),
            "vertex_fingerprints": [v.fingerprint() for v in systems] if len(systems) > 1 else None,
            "obscert_version": _version(), "objective": src.objective,
            "certified_decay_rate": None if rate is None else float(rate).hex(),
            "certified_decay_rate_decimal": None if rate is None else repr(float(rate)),
            "bound": None if src.objective in ("decay", "detectability certificate")
            or getattr(src.obj, "bound", None) is None else float(src.obj.bound),
            "verification": src.mode}


def radius_record(src: GainSource, chk: RoundingCheck) -> dict[str, Any]:
    """The shown robustness radius of an export (bounds rounded in the safe direction)."""
    from ..tolerances import fmt_lower, fmt_upper

    dist = getattr(src.obj, "distance", None)
    upper = None if dist is None or not math.isfinite(dist.upper) else float(fmt_upper(dist.upper))
    return {"lower": float(fmt_lower(chk.radius_after)), "data_rtol": chk.data_rtol,
            "holds_at_data_rtol": chk.radius_ok, "distance_upper": upper,
            "meaning": "every pair within relative distance 'lower' of the balanced (A, C) "
                       "(||[dA; dC]||_2 / ||[A_b; C_b]||_2) is stabilised by the exported gain; "
                       "no gain can exceed 'distance_upper'"}


def gain_json_text(src: GainSource, chk: RoundingCheck, name: str, problem: str | None,
                   forced: bool) -> str:
    """The JSON document of an exported gain (every matrix as ``float.hex`` and shortest decimal)."""
    s, dtype = src.system, chk.dtype
    L = chk.L_rounded

    def mat(M: NDArray[np.float64], dt_: str) -> dict[str, Any]:
        return {"shape": list(M.shape), "hex": [[float(x).hex() for x in row] for row in M],
                "decimal": [[shortest_decimal(float(x), dt_) for x in row] for row in M]}

    doc = {"format": EXPORT_FORMAT, "version": EXPORT_VERSION, "name": name, "dtype": dtype,
           "n": s.n, "p": s.p, "time_domain": "discrete" if s.discrete else "continuous",
           "dt": None if s.dt is None else float(s.dt).hex(),
           "dt_decimal": None if s.dt is None else repr(float(s.dt)),
           "state_names": list(s.state_names), "output_names": list(s.output_names),
           "provenance": provenance_record(src, problem), "L": mat(L, dtype),
           "P": mat(src.P, "float64"), "rounding_check": chk.to_dict(),
           "robustness_radius": radius_record(src, chk), "forced": forced}
    return json.dumps(doc, indent=1) + "\n"


@entry_point(models=())
def load_exported_json(text: str) -> dict[str, Any]:
    """Read :func:`export_gain` JSON back; ``L`` and ``P`` are reconstructed bit-exactly.

    Returns
    -------
    dict
        The document, with ``"L"`` an array of the exported ``dtype`` (``float32`` or
        ``float64``), ``"P"`` a float64 array, ``"dt"`` a float or None and
        ``"certified_decay_rate"`` in ``"provenance"`` a float or None.

    Raises
    ------
    ExportError
        For another format or version, a missing or malformed matrix, or when a decimal
        string disagrees with its ``float.hex`` value (the file was edited).
    """
    try:
        doc = parse_json_text(text)
    except ModelError as exc:
        raise ExportError(str(exc)) from None
    found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
    if found != EXPORT_FORMAT:
        raise ExportError(f"not an obscert gain export (format {found!r}, expected "
                          f"{EXPORT_FORMAT!r})")
    if doc.get("version") != EXPORT_VERSION:
        raise ExportError(f"gain export version {doc.get('version')!r} is not supported "
                          f"(expected {EXPORT_VERSION})")
    dtype = doc.get("dtype")
    if dtype not in DTYPES:
        raise ExportError(f"dtype must be one of {DTYPES}, found {dtype!r}")
    out = dict(doc)
    for key, kind in (("L", dtype), ("P", "float64")):
        try:
            m = doc[key]
            vals = np.array([[float.fromhex(h) for h in row] for row in m["hex"]], dtype=float)
            vals = vals.reshape(tuple(int(k) for k in m["shape"]))
            dec = np.array([[float(np.dtype(kind).type(d)) for d in row] for row in m["decimal"]],
                           dtype=float).reshape(vals.shape)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            raise ExportError(f"matrix {key} is missing or malformed: {exc!r}") from None
        same_type = np.array_equal(vals.astype(kind).astype(float), vals)
        if not (np.array_equal(vals, dec) and same_type):
            raise ExportError(f"matrix {key}: decimal and hex values disagree, or a value is not "
                              f"a {kind} number (edited file?)")
        out[key] = vals.astype(kind)
    try:
        out["dt"] = None if doc.get("dt") is None else float.fromhex(doc["dt"])
    except (TypeError, ValueError):
        raise ExportError(f"key 'dt' must be a float.hex string or null, found {doc.get('dt')!r}") from None
    prov = doc.get("provenance", {})
    if not isinstance(prov, dict):
        raise ExportError(f"key 'provenance' must be a table, found {type(prov).__name__}")
    prov = dict(prov)
    rate = prov.get("certified_decay_rate")
    try:
        prov["certified_decay_rate"] = None if rate is None else float.fromhex(rate)
    except (TypeError, ValueError):
        raise ExportError(f"key 'provenance.certified_decay_rate' must be a float.hex string or "
                          f"null, found {rate!r}") from None
    out["provenance"] = prov
    return out
