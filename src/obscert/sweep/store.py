"""Chunked, resumable results on disk: nothing lost, nothing twice.

Layout of an output directory ``DIR``::

    DIR/sweep.json                    the manifest: format, fingerprint, points, parameters
    DIR/chunks/chunk-<first>-<k>.parquet   finished chunks (k rows, first point index)
    DIR/results.parquet               the merged table, one row per point in point order
    DIR/results.csv                   optional; list columns as JSON text (format below)

Every file is written to a temporary name in the same directory and moved into place
with :func:`os.replace` (atomic on POSIX), so an interruption at any moment leaves either
a whole chunk or none.  A rerun reads the ``point`` column of every chunk and computes
only the points found in none; the merge sorts by point, drops repeats (a point can
appear twice only if chunks were copied in by hand: the first one read is kept) and
checks that every point is present exactly once.

The manifest's fingerprint (:attr:`obscert.sweep.SweepSpec.fingerprint`) guards against
mixing sweeps: resuming into a directory whose manifest has another fingerprint, or
chunks but no manifest, raises :class:`~obscert.errors.ProblemFileError` (naming
``DIR/sweep.json``); starting fresh (``resume=False``, ``--fresh``) deletes the old chunks
and results first.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from pathlib import Path
from typing import Any

from ..arrays import parse_json_text
from ..errors import ModelError, ProblemFileError
from .spec import SweepSpec, plain

__all__ = ["ChunkStore", "MANIFEST", "FORMAT", "read_manifest"]

MANIFEST = "sweep.json"
FORMAT = "obscert-sweep/1"


def _atomic_write(path: Path, write: Any) -> None:
    """``write(tmp_path)``, then move the temporary file onto ``path``."""
    tmp = path.with_name(f".tmp-{uuid.uuid4().hex}-{path.name}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def read_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of output directory ``out``.

    Raises
    ------
    ProblemFileError
        If it is missing, unreadable or not a sweep manifest.
    """
    path = Path(out) / MANIFEST
    try:
        doc = parse_json_text(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ProblemFileError("not a sweep output directory (no manifest)", file=str(path)) from None
    except (OSError, UnicodeDecodeError, ModelError) as exc:
        raise ProblemFileError(f"unreadable sweep manifest ({exc})", file=str(path)) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ProblemFileError(f"not a sweep manifest (format must be {FORMAT!r})",
                               file=str(path), key="format")
    return doc


class ChunkStore:
    """The chunk files of one sweep in one output directory (see the module docstring)."""

    def __init__(self, out: str | Path, spec: SweepSpec, *, resume: bool = True) -> None:
        self.out = Path(out)
        self.spec = spec
        self.chunks = self.out / "chunks"
        manifest = self.out / MANIFEST
        old_chunks = sorted(self.chunks.glob("chunk-*.parquet")) if self.chunks.is_dir() else []
        if resume and manifest.exists():
            doc = read_manifest(self.out)
            if doc.get("fingerprint") != spec.fingerprint:
                raise ProblemFileError(
                    f"{self.out} holds results of a different sweep ({doc.get('name')!r}, "
                    f"fingerprint {str(doc.get('fingerprint'))[:12]}, this sweep "
                    f"{spec.fingerprint[:12]}): the builder, fixed values, grid or certify "
                    "options changed; start fresh (--fresh, resume=False) or choose another "
                    "output directory", file=str(manifest), key="fingerprint")
        elif resume and old_chunks:
            raise ProblemFileError(f"{self.out}/chunks holds {len(old_chunks)} chunk file(s) but "
                                   "there is no manifest, so they cannot be matched to this sweep; "
                                   "start fresh (--fresh, resume=False) or choose another output "
                                   "directory", file=str(manifest))
        if not resume:
            if self.chunks.is_dir():
                shutil.rmtree(self.chunks)
            for name in ("results.parquet", "results.csv", MANIFEST):
                (self.out / name).unlink(missing_ok=True)
        self.chunks.mkdir(parents=True, exist_ok=True)
        for stale in self.chunks.glob(".tmp-*"):
            stale.unlink(missing_ok=True)
        if not manifest.exists():
            self._write_manifest()

    def _write_manifest(self) -> None:
        spec = self.spec
        doc = {"format": FORMAT, "name": spec.name, "fingerprint": spec.fingerprint,
               "builder": spec.builder_name, "points": len(spec.points),
               "parameters": list(spec.parameters), "kinds": dict(spec.kinds),
               "grid": None if spec.grid is None else [[k, plain(v)] for k, v in spec.grid.items()],
               "fixed": plain(spec.fixed), "certify": plain(spec.certify),
               "file": None if spec.path is None else str(spec.path)}
        text = json.dumps(doc, indent=1, allow_nan=True) + "\n"
        _atomic_write(self.out / MANIFEST, lambda p: p.write_text(text, encoding="utf-8"))

    def chunk_files(self) -> list[Path]:
        return sorted(self.chunks.glob("chunk-*.parquet"))

    def done_points(self) -> set[int]:
        """Point indices present in the finished chunks (unreadable chunks are removed)."""
        import pyarrow.parquet as pq

        done: set[int] = set()
        for path in self.chunk_files():
            try:
                points = pq.read_table(path, columns=["point"]).column("point").to_pylist()
            except Exception:  # noqa: BLE001 - a damaged file (not written by us): recompute its points
                path.unlink(missing_ok=True)
                continue
            done.update(points)
        return done

    def write_chunk(self, table: Any) -> Path:
        """Save a finished chunk atomically; return its path."""
        import pyarrow.parquet as pq

        first = int(table.column("point")[0].as_py())
        path = self.chunks / f"chunk-{first:09d}-{table.num_rows}.parquet"
        _atomic_write(path, lambda p: pq.write_table(table, p))
        return path

    def merge(self, *, csv: bool = False) -> Any:
        """Merge every chunk into ``results.parquet`` (and ``results.csv``); return the table.

        Raises
        ------
        ProblemFileError
            If a point is missing from the chunks (the sweep is not finished).
        """
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        from .rows import arrow_schema

        schema = arrow_schema(self.spec.parameters, self.spec.kinds)
        tables = [pq.read_table(p, schema=schema) for p in self.chunk_files()]
        table = pa.concat_tables(tables) if tables else schema.empty_table()
        order = pc.sort_indices(table, sort_keys=[("point", "ascending")])
        table = table.take(order)
        points = table.column("point").to_numpy()
        if len(points):
            keep = [0] + [i for i in range(1, len(points)) if points[i] != points[i - 1]]
            if len(keep) != len(points):
                table = table.take(pa.array(keep))
                points = table.column("point").to_numpy()
        n = len(self.spec.points)
        if len(points) != n or (n and (points[0] != 0 or points[-1] != n - 1)):
            raise ProblemFileError(f"the chunks hold {len(points)} of {n} points; rerun the sweep "
                                   "to compute the missing ones", file=str(self.chunks))
        _atomic_write(self.out / "results.parquet", lambda p: pq.write_table(table, p))
        if csv:
            write_csv(table, self.out / "results.csv")
        return table


def write_csv(table: Any, path: Path) -> None:
    """``table`` as CSV; list columns become JSON text (CSV has no lists).

    Format: a header line of the column names, one line per point; numbers in the
    shortest form that reads back exactly; an infinite bound (``distance_upper`` when no
    witness bounds the distance) as ``inf`` or ``-inf``; a missing value (null) as an
    empty field; text and lists quoted.  ``pandas.read_csv`` reads ``inf`` as the float
    infinity and an empty field as NaN; a spreadsheet, which has no infinity, shows the
    text ``inf`` in an otherwise numeric column (filter or compare it as text there).
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv

    cols = {}
    for f in table.schema:
        col = table.column(f.name)
        if pa.types.is_list(f.type):
            col = pa.array([None if v is None else json.dumps(v) for v in col.to_pylist()],
                           type=pa.string())
        cols[f.name] = col
    flat = pa.table(cols)
    _atomic_write(path, lambda p: pacsv.write_csv(flat, p))
