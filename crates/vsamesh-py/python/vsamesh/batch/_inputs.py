"""What a batch runs on: the input meshes (from paths, directories and manifest files) and
the name of each one's output files in the output directory."""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, List, Sequence, Union

from .._errors import OptionError

PathLike = Union[str, "os.PathLike[str]"]

#: Mesh file extensions a directory is searched for (case-insensitive).
MESH_SUFFIXES = (".obj", ".off", ".ply", ".stl")
#: Extensions of manifest files: one mesh path per line, or a CSV/TSV table with a ``path``
#: or ``file`` column; relative entries are relative to the manifest's folder.
MANIFEST_SUFFIXES = (".txt", ".lst", ".list", ".csv", ".tsv")


@dataclass(frozen=True)
class Item:
    """One input mesh of a batch.

    Attributes:
        path: the path as the inputs name it (a directory's files joined to the directory as
            given); the table's ``path`` column and its sort key.
        key: the absolute path, which (with the options hash) identifies the journal row.
        output: the output mesh, relative to the output directory (``/``-separated).
    """

    path: str
    key: str
    output: str

    def sibling(self, suffix: str) -> str:
        """The output name with its extension replaced by ``suffix`` (e.g.
        ``".labels.txt"``)."""
        stem, _ = os.path.splitext(self.output)
        return stem + suffix


def _manifest_entries(manifest: Path) -> List[str]:
    text = manifest.read_text(encoding="utf-8")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        return []
    head = lines[0]
    delimiter = "\t" if "\t" in head else ("," if "," in head else None)
    if delimiter is not None:
        columns = [c.strip().lower() for c in head.split(delimiter)]
        column = next((columns.index(c) for c in ("path", "file") if c in columns), None)
        if column is None:
            raise OptionError(
                f"{manifest}: a table manifest needs a 'path' or 'file' column "
                f"(its header is {head!r})"
            )
        rows = csv.reader(io.StringIO("\n".join(lines[1:])), delimiter=delimiter)
        return [r[column].strip() for r in rows if len(r) > column and r[column].strip()]
    return [ln.strip() for ln in lines]


def _is_under(path: Path, folder: Path) -> bool:
    try:
        path.relative_to(folder)
        return True
    except ValueError:
        return False


def _expand_one(p: Path, out_dir: Path) -> Iterable[Path]:
    if p.is_dir():
        for f in sorted(p.rglob("*")):
            if (
                f.suffix.lower() in MESH_SUFFIXES
                and f.is_file()
                and not _is_under(f.resolve(), out_dir)
            ):
                yield f
    elif p.suffix.lower() in MANIFEST_SUFFIXES and p.is_file():
        for entry in _manifest_entries(p):
            e = Path(entry)
            yield e if e.is_absolute() else p.parent / e
    else:
        # a mesh file, or a missing path: its row will say so
        yield p


def expand(inputs: Union[PathLike, Sequence[PathLike]], out_dir: PathLike, fmt: str) -> List[Item]:
    """The batch's meshes, sorted by ``path``, without repeats (by absolute path).

    ``inputs`` is a path or a list of paths; each is a mesh file, a directory (searched
    recursively for :data:`MESH_SUFFIXES`, skipping ``out_dir``) or a manifest file
    (:data:`MANIFEST_SUFFIXES`). Output names are the inputs' paths relative to the deepest
    folder holding them all, with the extension replaced by ``fmt``; two inputs that would
    share an output name (``a.obj``, ``a.off``) keep their extension (``a.obj.ply``).
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    out = Path(os.path.abspath(out_dir))
    seen: dict[str, str] = {}
    for given in inputs:
        for f in _expand_one(Path(given), out):
            key = os.path.abspath(f)
            seen.setdefault(key, str(f))
    if not seen:
        return []
    keys = sorted(seen, key=lambda k: (seen[k], k))
    root = os.path.commonpath([os.path.dirname(k) for k in keys])
    rel = {k: Path(os.path.relpath(k, root)).as_posix() for k in keys}
    names: dict[str, List[str]] = {}
    for k in keys:
        names.setdefault(os.path.splitext(rel[k])[0] + "." + fmt, []).append(k)
    output = {}
    for name, ks in names.items():
        for k in ks:
            output[k] = name if len(ks) == 1 else rel[k] + "." + fmt
    return [Item(path=seen[k], key=k, output=output[k]) for k in keys]
