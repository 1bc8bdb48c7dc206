"""The results of a batch: the journal (one JSON line per finished mesh, fsync'd, the source of
truth for resuming) and the tables rewritten from it atomically (CSV, and Parquet with
pyarrow).

Journal line: ``{"key": absolute input path, "hash": options hash, "row": {column: value}}``.
A run killed while appending leaves at most one partial last line, which is cut off when the
journal is reopened. The last line of a key wins.
"""

from __future__ import annotations

import csv
import importlib
import json
import os
from pathlib import Path
from typing import IO, Any, Callable, Dict, List, Optional, Tuple

Row = Dict[str, Any]

#: Names of the files a batch writes into its output directory.
JOURNAL = "journal.jsonl"
CSV_TABLE = "results.csv"
PARQUET_TABLE = "results.parquet"

#: Row statuses.
STATUSES = ("ok", "input_error", "meshing_failed", "timeout", "crashed")

#: The table's columns in order, with their types ("str", "int", "float", "bool"). Empty
#: (None) where a step did not run (e.g. every output column of a failed mesh).
COLUMNS: Tuple[Tuple[str, str], ...] = (
    ("path", "str"),  # input mesh, as the inputs name it
    ("status", "str"),  # one of STATUSES
    ("message", "str"),  # why it failed (None when ok)
    ("output", "str"),  # output mesh, relative to the output directory
    ("labels", "str"),  # labels file (one proxy id per input triangle), when asked
    ("partition", "str"),  # input mesh with per-face `proxy` (PLY), when asked
    ("input_vertices", "int"),  # vertices in the file (STL: 3 per triangle)
    ("input_faces", "int"),  # triangles as read (polygons triangulated)
    ("faces", "int"),  # triangles after load-time repair
    ("repair_welded_vertices", "int"),
    ("repair_degenerate_faces", "int"),
    ("repair_duplicate_faces", "int"),
    ("repair_flipped_faces", "int"),
    ("repair_non_orientable_components", "int"),
    ("repair_nonmanifold_edges_cut", "int"),
    ("repair_nonmanifold_vertices_split", "int"),
    ("repair_vertices_added", "int"),
    ("repair_unreferenced_vertices", "int"),
    ("k", "int"),  # proxies of the final partition
    ("k_raised_from", "int"),  # requested k when raise_k raised it
    ("error", "float"),  # final distortion (metric's units)
    ("seeding_error", "float"),
    ("iterations", "int"),  # Lloyd iterations run
    ("output_vertices", "int"),
    ("output_faces", "int"),  # polygons (or triangles with triangles=True)
    ("output_triangles", "int"),
    ("valid", "bool"),  # the output passed validation
    ("closed", "bool"),
    ("manifold", "bool"),
    ("hausdorff", "float"),  # symmetric Hausdorff distance input <-> output, when asked
    ("hausdorff_relative", "float"),  # the same over the input's bounding-box diagonal
    ("load_s", "float"),  # timings, seconds
    ("partition_s", "float"),
    ("meshing_s", "float"),
    ("hausdorff_s", "float"),
    ("total_s", "float"),  # wall time of the mesh, seen from the driver (its worker process)
    ("peak_memory_mb", "float"),  # the worker process's peak resident memory, MiB
)
COLUMN_NAMES = tuple(name for name, _ in COLUMNS)
#: Columns that vary between runs of the same batch (everything else is deterministic).
TIMING_COLUMNS = ("load_s", "partition_s", "meshing_s", "hausdorff_s", "total_s", "peak_memory_mb")


def empty_row(path: str) -> Row:
    """A row with every column None but ``path``."""
    row: Row = dict.fromkeys(COLUMN_NAMES)
    row["path"] = path
    return row


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory handles
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def optional_module(name: str) -> Any:
    """Imports an optional dependency (pyarrow, tqdm, distributed) by name, so the type
    checker does not analyse it for every user of vsamesh."""
    return importlib.import_module(name)


def replace_atomically(path: Path, write: Any, binary: bool = False) -> None:
    """Calls ``write(file)`` on a temporary file beside ``path``, fsyncs it and renames it
    over ``path``: readers see the old or the new file, never a half-written one."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb" if binary else "w", newline=None if binary else "") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
    _fsync_dir(path.parent)


class Journal:
    """The append-only journal of a batch in ``out_dir``."""

    def __init__(self, out_dir: Path, resume: bool) -> None:
        self.path = out_dir / JOURNAL
        self.rows: Dict[Tuple[str, str], Row] = {}
        if resume and self.path.exists():
            self._read()
        else:
            self.path.write_bytes(b"")
        self._file: IO[str] = open(self.path, "a", encoding="utf-8")

    def _read(self) -> None:
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            # a partial last line: the run was killed while appending it
            with open(self.path, "r+b") as f:
                f.truncate(end)
        for line in data[:end].splitlines():
            try:
                entry = json.loads(line)
                self.rows[(entry["key"], entry["hash"])] = entry["row"]
            except (ValueError, KeyError, TypeError):
                continue  # not a journal line: ignored (the table is rebuilt from the rest)

    def finished(self, key: str, options_hash: str) -> Optional[Row]:
        """The row of a mesh finished with these options, or None."""
        return self.rows.get((key, options_hash))

    def append(self, key: str, options_hash: str, row: Row) -> None:
        """Records a finished mesh durably (written and fsync'd before returning)."""
        self.rows[(key, options_hash)] = row
        self._file.write(json.dumps({"key": key, "hash": options_hash, "row": row}) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        """Closes the file."""
        self._file.close()


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(path: Path, rows: List[Row]) -> None:
    """Writes ``rows`` (in order) as CSV with the :data:`COLUMNS` header, atomically."""

    def write(f: IO[str]) -> None:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMN_NAMES)
        for row in rows:
            w.writerow([_csv_value(row.get(c)) for c in COLUMN_NAMES])

    replace_atomically(path, write)


def arrow_table(rows: List[Row]) -> Any:
    """``rows`` as a ``pyarrow.Table`` with the :data:`COLUMNS` schema."""
    pa = optional_module("pyarrow")
    types = {"str": pa.string(), "int": pa.int64(), "float": pa.float64(), "bool": pa.bool_()}
    schema = pa.schema([(name, types[kind]) for name, kind in COLUMNS])
    return pa.Table.from_pylist([{c: r.get(c) for c in COLUMN_NAMES} for r in rows], schema)


def write_parquet(path: Path, rows: List[Row]) -> None:
    """Writes ``rows`` as Parquet (needs pyarrow), atomically."""
    pq = optional_module("pyarrow.parquet")
    table = arrow_table(rows)
    replace_atomically(path, lambda f: pq.write_table(table, f), binary=True)


def have_pyarrow() -> bool:
    """Whether pyarrow can be imported (Parquet output)."""
    try:
        optional_module("pyarrow.parquet")
    except ImportError:
        return False
    return True


def read_csv(path: Path) -> List[Row]:
    """Reads a results CSV back into typed rows (None for empty cells)."""
    kinds = dict(COLUMNS)
    conv: Dict[str, Callable[[str], Any]] = {
        "str": str,
        "int": int,
        "float": float,
        "bool": lambda s: s == "true",
    }
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for rec in csv.DictReader(f):
            rows.append(
                {c: (None if v == "" else conv[kinds.get(c, "str")](v)) for c, v in rec.items()}
            )
    return rows
