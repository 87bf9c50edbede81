"""The table of a batch: one row per flight, Parquet (pyarrow) or CSV, written as it grows.

The folder of a batch holds ``batch.json`` (its spec: mission, overrides, ``--vary``, seed
start) and ``flights.parquet`` (or ``flights.csv``). The table is rewritten whole (to a
temporary file, then renamed: an interrupted write leaves the last complete table) at most
every ``flush_s`` seconds and at the end, so an interrupted batch loses at most that much;
started again with the same spec it flies only the flights the table does not hold
(:meth:`Table.missing`). A folder holding another spec's batch is refused.

Columns are the union of the rows' keys, in the order first seen; a column whose values mix
numbers and text is stored as text.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from apps.errors import UsageError

__all__ = ["Table", "open_batch"]

FORMATS = ("parquet", "csv")


def open_batch(folder: Path, spec_doc: dict, fmt: str) -> Table:
    """The table of the batch in ``folder`` (created; checked against ``spec_doc``)."""
    if fmt not in FORMATS:
        raise UsageError(f"--format {fmt}: expected parquet or csv")
    folder.mkdir(parents=True, exist_ok=True)
    doc_path = folder / "batch.json"
    if doc_path.exists():
        try:
            old = json.loads(doc_path.read_text())
        except ValueError:
            raise UsageError(f"{doc_path}: not JSON (not a batch folder?)") from None
        if old.get("spec") != spec_doc:
            diff = sorted(k for k in {**old.get("spec", {}), **spec_doc}
                          if old.get("spec", {}).get(k) != spec_doc.get(k))
            raise UsageError(f"--out {folder}: it holds another batch (differing in "
                             f"{', '.join(diff)}); give another --out or remove it")
        fmt = old.get("format", fmt)
    else:
        doc_path.write_text(json.dumps({"spec": spec_doc, "format": fmt}, indent=2))
    return Table(folder / f"flights.{fmt}", fmt)


class Table:
    """Rows of flights, keyed by ``ident`` (run and levels, see :class:`apps.batch.plan.Flight`).

    Parameters
    ----------
    path : Path
        ``flights.parquet`` or ``flights.csv``; read if it exists.
    fmt : str
        ``parquet`` or ``csv``.
    flush_s : float
        Least wall time between rewrites of the file (s).
    """

    def __init__(self, path: Path, fmt: str, flush_s: float = 2.0) -> None:
        self.path, self.fmt, self.flush_s = Path(path), fmt, float(flush_s)
        self.rows: list[dict] = self._read() if self.path.exists() else []
        self._dirty = False
        self._last = 0.0

    def _read(self) -> list[dict]:
        if self.fmt == "parquet":
            import pyarrow.parquet as pq

            rows = pq.read_table(self.path).to_pylist()
        else:
            import pyarrow.csv as pcsv

            rows = pcsv.read_csv(self.path).to_pylist()
        return [{k: v for k, v in r.items() if v is not None} for r in rows]  # null: no key

    @staticmethod
    def ident(row: dict, factor_keys: list[str]) -> tuple:
        """The key of a row: its run and its levels as text."""
        return (int(row["run"]), *(str(row.get(k)) for k in factor_keys))

    def done(self, factor_keys: list[str], retry_errors: bool = False) -> set[tuple]:
        """Idents of the flights the table holds (those with ``status = error`` left out
        with ``retry_errors``)."""
        return {self.ident(r, factor_keys) for r in self.rows
                if not (retry_errors and r.get("status") == "error")}

    def missing(self, flights: list, factor_keys: list[str], retry_errors: bool = False) -> list:
        """The flights not in the table yet."""
        have = self.done(factor_keys, retry_errors)
        return [f for f in flights if f.ident not in have]

    def add(self, row: dict, factor_keys: list[str]) -> None:
        """Add (or replace, for a flight flown again) a row; rewrite the file when due."""
        key = self.ident(row, factor_keys)
        self.rows = [r for r in self.rows if self.ident(r, factor_keys) != key]
        self.rows.append(row)
        self._dirty = True
        if time.monotonic() - self._last >= self.flush_s:
            self.write()

    def write(self) -> None:
        """Rewrite the file now (if anything changed)."""
        if not self._dirty:
            return
        table = _arrow(sorted(self.rows, key=lambda r: (int(r["run"]), str(r.get("flight")))))
        tmp = self.path.with_name(self.path.name + ".tmp")
        if self.fmt == "parquet":
            import pyarrow.parquet as pq

            pq.write_table(table, tmp)
        else:
            import pyarrow.csv as pcsv

            pcsv.write_csv(table, tmp)
        os.replace(tmp, self.path)
        self._dirty = False
        self._last = time.monotonic()


def _arrow(rows: list[dict]):
    """A pyarrow table of the rows: a column per key (first seen first), nulls where a row
    lacks it; a column mixing numbers and text becomes text."""
    import pyarrow as pa

    keys: dict[str, None] = {}
    for r in rows:
        keys.update(dict.fromkeys(r))
    cols = {}
    for k in keys:
        values = [r.get(k) for r in rows]
        try:
            cols[k] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            cols[k] = pa.array([None if v is None else str(v) for v in values], pa.string())
    return pa.table(cols)
