"""LinearSystem: a validated, immutable linear state-space model.

    continuous time (dt is None):  dx/dt = A x + B u,        y = C x + D u
    discrete time   (dt > 0):      x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]

Only ``A`` and ``C`` matter for observability and detectability; ``B`` (inputs, or noise
inputs) enters the four-part Kalman decomposition and the filters.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arrays import frozen, matrix_from_json, matrix_to_json
from .errors import ModelError

__all__ = ["MAX_ENTRY_MAGNITUDE", "LinearSystem", "as_real_matrix", "as_square_matrix"]


def _shape_text(shape: tuple[int | str, ...]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ")"


#: Largest accepted entry magnitude, 2**500 (about 3.3e150): squares of entries, sums of
#: ``n**2`` of them and products of two such matrices stay far below the binary64 overflow
#: threshold (about 1.8e308), so every rounding-error bound of :mod:`obscert.verify` is finite.
MAX_ENTRY_MAGNITUDE = 2.0**500


def as_real_matrix(
    name: str,
    value: ArrayLike,
    shape: tuple[int | None, int | None] = (None, None),
    *,
    allow_empty: bool = False,
    max_magnitude: float | None = None,
) -> NDArray[np.float64]:
    """Convert ``value`` to a finite real 2-D float array or raise :class:`ModelError`.

    Parameters
    ----------
    name
        Name of the matrix, used in error messages (``"A"``, ``"C"``...).
    value
        Nested sequence or array.  A 1-D sequence is *not* promoted: pass 2-D data.
    shape
        Expected ``(rows, cols)``; ``None`` leaves a dimension free.
    allow_empty
        Whether a dimension of size 0 is acceptable.
    max_magnitude
        Largest accepted entry magnitude (``None``: any finite value).  The matrices of a
        :class:`LinearSystem` use :data:`MAX_ENTRY_MAGNITUDE`.

    Raises
    ------
    ModelError
        For strings, ragged nesting, complex, boolean-free non-numeric, NaN or infinite
        entries, entries above ``max_magnitude`` in magnitude, wrong dimension
        count, wrong shape, or an unexpected empty matrix.  The message names the matrix,
        the expected and the found shape, or the bad index.
    """
    expected = _shape_text(tuple("*" if s is None else s for s in shape))
    if isinstance(value, (str, bytes)):
        raise ModelError(f"matrix {name} must be numeric with shape {expected}, found a string")
    try:
        arr = np.asarray(value)
    except ValueError as exc:  # ragged nesting in recent numpy
        raise ModelError(
            f"matrix {name} must be a rectangular array of shape {expected}; "
            f"found ragged nested sequences ({exc})"
        ) from None
    if arr.dtype == object:
        raise ModelError(
            f"matrix {name} must be a rectangular numeric array of shape {expected}; "
            "found ragged or non-numeric entries"
        )
    if arr.dtype.kind in "USV":
        raise ModelError(f"matrix {name} must be numeric with shape {expected}, found text entries")
    if arr.dtype.kind == "c":
        bad = np.argwhere(np.asarray(arr).imag != 0)
        where = (f" (first nonzero imaginary part at index {tuple(int(i) for i in bad[0])})"
                 if bad.size else "")
        raise ModelError(f"matrix {name} must be real, found complex dtype{where}")
    if arr.dtype.kind == "b":
        raise ModelError(f"matrix {name} must be real numbers, found booleans (dtype bool)")
    if arr.dtype.kind not in "iuf":
        raise ModelError(f"matrix {name} must be numeric, found dtype {arr.dtype}")
    if arr.ndim != 2:
        raise ModelError(
            f"matrix {name} must be 2-D with shape {expected}, found {arr.ndim}-D array "
            f"of shape {_shape_text(arr.shape)}"
        )
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise ModelError(
                f"matrix {name} must have shape {expected}, found {_shape_text(arr.shape)}"
            )
    if not allow_empty and 0 in arr.shape:
        raise ModelError(f"matrix {name} must not be empty, found shape {_shape_text(arr.shape)}")
    out = arr.astype(np.float64, copy=True)
    finite = np.isfinite(out)
    if not finite.all():
        idx = tuple(int(i) for i in np.argwhere(~finite)[0])
        raise ModelError(f"matrix {name} must be finite, found {float(out[idx])!r} at index {idx}")
    if max_magnitude is not None and (big := np.abs(out) > max_magnitude).any():
        idx = tuple(int(i) for i in np.argwhere(big)[0])
        raise ModelError(
            f"matrix {name} has an entry of magnitude {abs(float(out[idx])):.3g} at index {idx}; "
            f"entries must be at most {max_magnitude:.3g} in magnitude so that products, "
            "squares and norms stay finite: rescale the units of time, states or outputs"
        )
    return out


def as_square_matrix(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """:func:`as_real_matrix` of a square matrix named ``name``.

    Raises
    ------
    ModelError
        As :func:`as_real_matrix`, and for a matrix that is not square (the message names
        the matrix and its shape).
    """
    m = as_real_matrix(name, value)
    if m.shape[0] != m.shape[1]:
        raise ModelError(f"matrix {name} must be square, found shape {m.shape}")
    return m


def _names(kind: str, given: Sequence[str] | None, count: int, default_prefix: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{default_prefix}{i}" for i in range(count))
    if isinstance(given, str):
        raise ModelError(f"{kind} must be a sequence of {count} strings, found a single string {given!r}")
    names = tuple(given)
    if len(names) != count:
        raise ModelError(f"{kind} must have {count} entries, found {len(names)}")
    for i, nm in enumerate(names):
        if not isinstance(nm, str) or not nm:
            raise ModelError(f"{kind}[{i}] must be a non-empty string, found {nm!r}")
    seen: dict[str, int] = {}
    for i, nm in enumerate(names):
        if nm in seen:
            raise ModelError(f"{kind} must be unique: {nm!r} appears at {seen[nm]} and {i}")
        seen[nm] = i
    return names


def _check_dt(dt: Any) -> float | None:
    if dt is None:
        return None
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ModelError(f"dt must be None (continuous time) or a positive number, found {dt!r}")
    try:
        value = float(dt)
    except OverflowError:
        raise ModelError(f"dt must be a finite positive number, found {dt!r} (too large for "
                         "binary64)") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ModelError(f"dt must be None (continuous time) or a finite positive number, found {dt!r}")
    return value


def _extent(value: Any, axis: int) -> int | None:
    """Size of a matrix-like ``value`` along ``axis`` (0 for None; None if not a matrix)."""
    if value is None:
        return 0
    try:
        shape = np.shape(value)
    except ValueError:  # ragged: validation will name it
        return None
    return shape[axis] if len(shape) == 2 else None


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_string(text: str) -> str:
    """A TOML basic string (JSON's escapes are valid TOML)."""
    return json.dumps(text, ensure_ascii=False)


def _toml_key(name: str) -> str:
    """``name`` as a TOML key: bare where TOML allows, else quoted.  A name of digits only
    is quoted too (a bare digit key means an index in a by-name matrix)."""
    return name if _BARE_KEY.match(name) and not name.isdigit() else _toml_string(name)


@dataclass(frozen=True, eq=False, init=False)
class LinearSystem:
    """A validated, immutable linear state-space model ``(A, B, C, D, dt)``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    C : array_like, shape (p, n)
        Output (measurement) matrix.
    B : array_like, shape (n, m), optional
        Input matrix; ``None`` means no inputs (stored as an ``(n, 0)`` array).
    D : array_like, shape (p, m), optional
        Feedthrough; ``None`` means zero.
    dt : float, optional
        ``None`` for continuous time, a finite positive sample time for discrete time.
    state_names, output_names, input_names : sequence of str, optional
        Unique names; defaults ``x0..``, ``y0..``, ``u0..``.

    Notes
    -----
    Arrays are copied and made read-only.  Equality is identity; compare systems with
    :meth:`fingerprint`, a SHA-256 of the exact binary64 data.
    """

    A: NDArray[np.float64]
    C: NDArray[np.float64]
    B: NDArray[np.float64]
    D: NDArray[np.float64]
    dt: float | None
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    input_names: tuple[str, ...]
    _hash: list[str] = field(repr=False)

    def __init__(
        self,
        A: ArrayLike,
        C: ArrayLike,
        B: ArrayLike | None = None,
        D: ArrayLike | None = None,
        dt: float | None = None,
        state_names: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        input_names: Sequence[str] | None = None,
    ) -> None:
        a = as_real_matrix("A", A, max_magnitude=MAX_ENTRY_MAGNITUDE)
        n = a.shape[0]
        if a.shape[1] != n:
            raise ModelError(f"matrix A must be square, found shape {_shape_text(a.shape)}")
        c = as_real_matrix("C", C, (None, n), max_magnitude=MAX_ENTRY_MAGNITUDE)
        p = c.shape[0]
        if B is None:
            b = np.zeros((n, 0))
        else:
            b = as_real_matrix("B", B, (n, None), max_magnitude=MAX_ENTRY_MAGNITUDE)
        m = b.shape[1]
        if D is None:
            d = np.zeros((p, m))
        else:
            d = as_real_matrix("D", D, (p, m), allow_empty=(m == 0),
                               max_magnitude=MAX_ENTRY_MAGNITUDE)
        setattr_ = object.__setattr__
        setattr_(self, "A", frozen(a))
        setattr_(self, "C", frozen(c))
        setattr_(self, "B", frozen(b))
        setattr_(self, "D", frozen(d))
        setattr_(self, "dt", _check_dt(dt))
        setattr_(self, "state_names", _names("state_names", state_names, n, "x"))
        setattr_(self, "output_names", _names("output_names", output_names, p, "y"))
        setattr_(self, "input_names", _names("input_names", input_names, m, "u"))
        setattr_(self, "_hash", [])

    # ----------------------------------------------------------------- basic facts
    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def p(self) -> int:
        """Number of outputs."""
        return int(self.C.shape[0])

    @property
    def m(self) -> int:
        """Number of inputs (0 when ``B`` was not given)."""
        return int(self.B.shape[1])

    @property
    def discrete(self) -> bool:
        """True for a discrete-time system."""
        return self.dt is not None

    def __repr__(self) -> str:
        kind = "continuous" if self.dt is None else f"discrete, dt={self.dt:g}"
        return f"LinearSystem(n={self.n}, p={self.p}, m={self.m}, {kind})"

    # ----------------------------------------------------------------- derived systems
    def replace(self, **changes: Any) -> LinearSystem:
        """Return a new system with some fields replaced (validated again).

        Replacing ``B`` by one with another number of columns (or by None) also resets
        ``D`` and ``input_names`` to their defaults unless they are given too; likewise a
        new ``C`` with another number of rows resets ``D`` and ``output_names``.
        """
        fields: dict[str, Any] = dict(
            A=self.A, C=self.C, B=self.B if self.m else None, D=self.D if self.m else None,
            dt=self.dt, state_names=self.state_names, output_names=self.output_names,
            input_names=self.input_names if self.m else None,
        )
        if "B" in changes and _extent(changes["B"], 1) != self.m:
            fields["D"], fields["input_names"] = None, None
        if "C" in changes and _extent(changes["C"], 0) != self.p:
            fields["D"], fields["output_names"] = None, None
        fields.update(changes)
        return LinearSystem(**fields)

    def fingerprint(self) -> str:
        """SHA-256 (hex) of the exact binary64 data, the time domain and the dimensions."""
        if not self._hash:
            h = hashlib.sha256()
            h.update(b"obscert-system-v1")
            for mat in (self.A, self.C, self.B, self.D):
                h.update(repr(mat.shape).encode())
                h.update(np.ascontiguousarray(mat, dtype="<f8").tobytes())
            h.update(b"dt=" + (b"none" if self.dt is None else float(self.dt).hex().encode()))
            self._hash.append(h.hexdigest())
        return self._hash[0]

    # ----------------------------------------------------------------- serialisation
    def to_dict(self) -> dict[str, Any]:
        """Lossless JSON-ready dictionary (matrices as ``float.hex``)."""
        return {
            "A": matrix_to_json(self.A),
            "C": matrix_to_json(self.C),
            "B": matrix_to_json(self.B) if self.m else None,
            "D": matrix_to_json(self.D) if self.m else None,
            "dt": None if self.dt is None else float(self.dt).hex(),
            "state_names": list(self.state_names),
            "output_names": list(self.output_names),
            "input_names": list(self.input_names),
            "fingerprint": self.fingerprint(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LinearSystem:
        """Inverse of :meth:`to_dict`; checks the stored fingerprint when present.

        Raises
        ------
        ModelError
            Naming the key that is missing or malformed.
        """
        if not isinstance(data, dict):
            raise ModelError(f"a stored system must be a table, found {type(data).__name__}")
        for key in ("A", "C"):
            if key not in data:
                raise ModelError(f"stored system: missing key {key!r}")

        def matrix(key: str) -> Any:
            value = data.get(key)
            try:
                return None if value is None else matrix_from_json(
                    value if isinstance(value, dict) else {"not a table": value})
            except ModelError as exc:
                raise ModelError(f"stored system: key {key!r}: {exc}") from None

        dt = data.get("dt")
        if dt is not None and not isinstance(dt, str):
            raise ModelError(f"stored system: key 'dt' must be a float.hex string, found {dt!r}")
        try:
            dt_value = None if dt is None else float.fromhex(dt)
        except ValueError:
            raise ModelError(f"stored system: key 'dt' is not a float.hex string: {dt!r}") from None
        sys = cls(
            matrix("A"),
            matrix("C"),
            B=matrix("B"),
            D=matrix("D"),
            dt=dt_value,
            state_names=data.get("state_names"),
            output_names=data.get("output_names"),
            input_names=data.get("input_names") or None,
        )
        stored = data.get("fingerprint")
        if stored is not None and stored != sys.fingerprint():
            raise ModelError("system dictionary is corrupt: its fingerprint does not match its matrices")
        return sys

    # ----------------------------------------------------------------- problem files
    def to_toml(self, name: str = "model", *, source: str = "") -> str:
        """A problem file (TOML text) holding this system, matrices written by name.

        Only the nonzero entries are written, ``A.row.column = value`` with states,
        outputs and inputs named (:mod:`obscert.problems.named_matrices`); values are the
        shortest decimals that read back to the same binary64 numbers (and ``-0.0`` is
        kept), so loading the text gives a system with the same :meth:`fingerprint` and
        names.

        Parameters
        ----------
        name : str
            ``[problem] name``.
        source : str
            ``[problem] source`` (where the model comes from), if any.

        Returns
        -------
        str
            The file's text: ``[problem]`` and ``[system]``, and a commented ``[expect]``
            to fill in.
        """
        lines = ["[problem]", f"name = {_toml_string(name)}"]
        if source:
            lines.append(f"source = {_toml_string(source)}")
        lines += ["", "[system]"]
        if self.dt is not None:
            lines.append(f"dt = {float(self.dt)!r}")
        for key, names in (("state_names", self.state_names), ("output_names", self.output_names),
                           ("input_names", self.input_names if self.m else ())):
            if names:
                lines.append(f"{key} = [" + ", ".join(_toml_string(x) for x in names) + "]")
        axes = {"A": (self.state_names, self.state_names), "B": (self.state_names, self.input_names),
                "C": (self.output_names, self.state_names), "D": (self.output_names, self.input_names)}
        for key in ("A", "B", "C", "D"):
            mat = getattr(self, key)
            if key in "BD" and not self.m:
                continue
            rows, cols = axes[key]
            entries = [(i, j) for i, j in zip(*np.nonzero(mat))]
            entries += [(i, j) for i, j in zip(*np.nonzero((mat == 0) & np.signbit(mat)))]
            lines += ["", f"[system.{key}]" + ("" if entries else "   # all zero")]
            lines += [f"{_toml_key(rows[i])}.{_toml_key(cols[j])} = {float(mat[i, j])!r}"
                      for i, j in sorted(entries)]
        lines += ["", "# [expect]                  # uncomment to make this file a regression test",
                  "# verdict = \"detectable\"", f"# rank = {self.n}", ""]
        return "\n".join(lines)

    # ----------------------------------------------------------------- python-control
    @classmethod
    def from_control(cls, ss: Any) -> LinearSystem:
        """Build from a ``control.StateSpace``.

        python-control's ``dt=0`` (continuous) maps to ``None``; ``dt=True`` (discrete,
        unspecified sample time) is rejected because obscert needs the sample time.
        """
        try:
            A, B, C, D = ss.A, ss.B, ss.C, ss.D
            dt = ss.dt
        except AttributeError:
            raise ModelError(
                f"from_control expects a control.StateSpace, found {type(ss).__name__}"
            ) from None
        if dt is True:
            raise ModelError("from_control: the StateSpace has dt=True (unspecified sample time); "
                             "give a number")
        if dt is None or dt == 0:
            dt_out = None
        else:
            dt_out = float(dt)
        names = {}
        for attr, key in (("state_labels", "state_names"), ("output_labels", "output_names"),
                          ("input_labels", "input_names")):
            labels = getattr(ss, attr, None)
            if labels:
                names[key] = list(labels)
        B = np.asarray(B, dtype=float)
        if B.shape[1] == 0:
            B, D = None, None
            names.pop("input_names", None)
        return cls(np.asarray(A), np.asarray(C), B=B, D=None if D is None else np.asarray(D),
                   dt=dt_out, **names)

    def to_control(self, *, zero_input: bool = False) -> Any:
        """Return an equivalent ``control.StateSpace`` (names carried as labels).

        Parameters
        ----------
        zero_input
            python-control cannot represent a system with no inputs.  For such a system
            (``m == 0``) this must be set to add one explicit zero input column named
            ``"u_zero"``; otherwise :class:`ModelError` is raised.
        """
        import control

        dt = 0 if self.dt is None else self.dt
        B, D, inputs = np.array(self.B), np.array(self.D), list(self.input_names)
        if self.m == 0:
            if not zero_input:
                raise ModelError(
                    "to_control: the system has no inputs (B is n x 0), which python-control "
                    "cannot represent; pass B, or zero_input=True to add one zero input column"
                )
            B, D, inputs = np.zeros((self.n, 1)), np.zeros((self.p, 1)), ["u_zero"]
        return control.ss(
            np.array(self.A), B, np.array(self.C), D, dt,
            states=list(self.state_names), outputs=list(self.output_names), inputs=inputs,
        )
