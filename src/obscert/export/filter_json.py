"""The JSON form of an exported discrete-time filter, and its bit-exact reader.

The document (format :data:`FILTER_FORMAT`, version :data:`FILTER_VERSION`) holds the
rounded ``Phi``, ``H``, ``K`` (each entry as ``float.hex`` and as the shortest decimal of
the chosen type), ``dt``, the form, the state and output names, for a Kalman filter
``Q_d``, ``R`` and the steady-state covariances (binary64), the data of the arithmetic
bound (the certificate matrix ``P`` and scaling, the contraction factor, the power sum
``S_N``; :mod:`obscert.export.filter_check`), the proven discretisation error, the
certificate summary and the provenance.  :func:`load_exported_filter` rebuilds the matrices
bit for bit and refuses a document whose decimal and hex values disagree.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import parse_json_text
from ..errors import ModelError
from .filter_check import CertifiedFilter
from .json_document import obscert_version, shortest_decimal
from .rounding import DTYPES, ExportError

__all__ = ["FILTER_FORMAT", "FILTER_VERSION", "filter_json_text", "load_exported_filter"]

FILTER_FORMAT = "obscert-discrete-filter"
FILTER_VERSION = 1
_ROUNDED = ("Phi", "H", "K")
_EXACT = ("Q_d", "R_d", "prior_covariance", "posterior_covariance", "P", "power_sum",
          "Phi_error")


def _pair(M: NDArray[np.float64], dtype: str) -> dict[str, Any]:
    return {"hex": [[float(x).hex() for x in row] for row in M],
            "decimal": [[shortest_decimal(float(x), dtype) for x in row] for row in M]}


def filter_json_text(cert: CertifiedFilter, name: str, problem: str | None) -> str:
    """The JSON text (module docstring)."""
    f, c = cert.filter, cert.check
    sys = f.system
    extra = {"Q_d": f.Q_d, "R_d": f.R_d, "prior_covariance": f.prior_covariance,
             "posterior_covariance": f.posterior_covariance, "P": c.P,
             "power_sum": c.power_sum, "Phi_error": f.Phi_error}
    doc: dict[str, Any] = {
        "format": FILTER_FORMAT, "version": FILTER_VERSION, "name": name, "dtype": c.dtype,
        "form": f.form, "dt": float(f.dt).hex(), "dt_decimal": repr(float(f.dt)),
        "n": sys.n, "p": sys.p, "state_names": list(sys.state_names),
        "output_names": list(sys.output_names), "units": None,
        "source": f.source, "gain_method": f.gain_method, "match_error": f.match_error,
        "matrices": {k: _pair(np.asarray(v), c.dtype) for k, v in
                     (("Phi", c.Phi), ("H", c.H), ("K", c.K))},
        "binary64": {k: None if v is None else _pair(np.asarray(v), "float64")
                     for k, v in extra.items()},
        "state_scale": [float(x).hex() for x in c.state_scale],
        "certificate": {**c.to_dict(), "p_lower_hex": float(c.p_lower).hex(),
                        "p_upper_hex": float(c.p_upper).hex(),
                        "contraction_hex": float(c.contraction).hex(), "forced": cert.forced},
        "provenance": {"problem": problem, "obscert_version": obscert_version(),
                       "model_fingerprint": (f.continuous or sys).fingerprint(),
                       "discretised": f.continuous is not None},
    }
    return json.dumps(doc, indent=1) + "\n"


def _read(entry: Any, key: str, kind: str) -> NDArray[np.float64]:
    try:
        vals = np.array([[float.fromhex(x) for x in row] for row in entry["hex"]], dtype=float)
        dec = np.array([[float(np.dtype(kind).type(x)) for x in row] for row in entry["decimal"]],
                       dtype=float)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise ExportError(f"matrix {key} is missing or malformed: {exc!r}") from None
    same = np.array_equal(vals.astype(kind).astype(float), vals)
    if vals.shape != dec.shape or not (np.array_equal(vals, dec) and same):
        raise ExportError(f"matrix {key}: decimal and hex values disagree, or a value is not a "
                          f"{kind} number (edited file?)")
    return vals


def load_exported_filter(text: str) -> dict[str, Any]:
    """Read a document of :func:`filter_json_text`: the matrices bit for bit (binary64
    arrays holding the exported values), ``dt``, names and the certificate summary.

    Raises
    ------
    ExportError
        Another format or version, a malformed matrix, or decimal and hex values that
        disagree.
    """
    try:
        doc = parse_json_text(text)
    except ModelError as exc:
        raise ExportError(str(exc)) from None
    if not isinstance(doc, dict) or doc.get("format") != FILTER_FORMAT:
        raise ExportError(f"not an {FILTER_FORMAT!r} document")
    if doc.get("version") != FILTER_VERSION:
        raise ExportError(f"unsupported {FILTER_FORMAT} version {doc.get('version')!r}; this "
                          f"obscert reads version {FILTER_VERSION}")
    dtype = doc.get("dtype")
    if dtype not in DTYPES:
        raise ExportError(f"dtype must be one of {DTYPES}, found {dtype!r}")
    out: dict[str, Any] = {k: doc.get(k) for k in ("name", "dtype", "form", "state_names",
                                                   "output_names", "source", "certificate")}
    for table in ("matrices", "binary64"):
        if not isinstance(doc.get(table, {}), dict):
            raise ExportError(f"key {table!r} must be a table of matrices, found "
                              f"{type(doc.get(table)).__name__}")
    for key in _ROUNDED:
        out[key] = _read(doc.get("matrices", {}).get(key), key, dtype)
    for key in _EXACT:
        entry = doc.get("binary64", {}).get(key)
        out[key] = None if entry is None else _read(entry, key, "float64")
    try:
        out["dt"] = float.fromhex(doc["dt"])
    except (KeyError, TypeError, ValueError):
        raise ExportError(f"key 'dt' must be a float.hex string, found {doc.get('dt')!r}") from None
    try:
        out["state_scale"] = np.array([float.fromhex(x) for x in doc["state_scale"]])
    except (KeyError, TypeError, ValueError):
        raise ExportError("key 'state_scale' must be a list of float.hex strings") from None
    return out
