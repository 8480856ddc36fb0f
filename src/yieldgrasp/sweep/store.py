"""A sweep's output folder: rows written chunk by chunk, atomically, so an interrupted sweep resumes exactly.

Layout of ``DIR``: ``sweep.toml`` (the sweep file), ``manifest.json`` (what decides the cases: a fingerprint, the
case count, the chunking), ``parts/chunk-NNNNNN.json`` (the rows of one finished chunk, written to a temporary
file and renamed into place, so a part is either whole or absent), and at the end ``results.parquet`` and
``results.csv`` (every row, in case order). ``--resume`` reads the parts and runs only the chunks without one:
an interrupt loses no finished case and a resumed sweep repeats none.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from yieldgrasp.exceptions import OutputError
from yieldgrasp.runfolder import honour_umask

FORMAT = 1  # row layout version, part of the manifest: a resume never mixes layouts


def atomic_write(path: Path, data: bytes) -> None:
    """Write a file so that it is either complete or absent (temporary file, fsync, rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        honour_umask(Path(tmp))  # mkstemp's 0600 would stay on the result
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _check_folder(folder: Path, manifest: Path) -> None:
    """Refuse an output folder that is not a sweep's.

    The working folder or one above it, a file, or a folder that holds files but no manifest.json (a user's: its
    results.csv and summary.json would be overwritten).

    Raises:
        OutputError: Naming the folder and the fix.
    """
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"--out {folder} is a file, not a folder: choose another --out")
    cwd, target = Path.cwd().resolve(), folder.resolve()
    if target == cwd or target in cwd.parents:
        raise OutputError(
            f"--out {folder} is the working folder or holds it; a sweep writes manifest.json, parts/ and results.* "
            "into its folder: choose a new one (default: sweeps/<name>)"
        )
    if folder.is_dir() and not manifest.exists() and any(folder.iterdir()):
        raise OutputError(
            f"{folder} holds files but no sweep (no manifest.json), so yieldgrasp will not write there: choose another "
            "--out, or move the files away yourself"
        )


class SweepStore:
    """The output folder of one sweep.

    Args:
        folder: The folder.
        manifest: What decides the cases (fingerprint, cases, chunk size, analysis_only, format).
        sweep_text: The sweep file's text, kept beside the results.
        resume: Continue a sweep already in the folder (else the folder must hold no results).

    Raises:
        OutputError: Results already there without ``resume``, or from a different sweep with it.
    """

    def __init__(self, folder: str | Path, manifest: dict[str, Any], sweep_text: str, resume: bool):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self.manifest = {**manifest, "format": FORMAT}
        path = self.folder / "manifest.json"
        _check_folder(self.folder, path)
        if path.exists():
            old = json.loads(path.read_text(encoding="utf-8"))
            if not resume:
                raise OutputError(
                    f"{self.folder} already holds a sweep; pass --resume to finish it or choose another --out"
                )
            # What decides the rows must match; where and from which commit they were made (provenance) need not.
            keys = (set(old) | set(self.manifest)) - {"provenance"}
            diff = sorted(k for k in keys if old.get(k) != self.manifest.get(k))
            if diff:
                raise OutputError(
                    f"{self.folder} holds a different sweep (differs in {', '.join(diff)}); resume only with the same "
                    "sweep file, base scenario, --analysis-only setting and package versions"
                )
        else:
            atomic_write(path, json.dumps(self.manifest, indent=1).encode())
            atomic_write(self.folder / "sweep.toml", sweep_text.encode())
        for stale in self.parts.glob(".*.tmp") if self.parts.exists() else ():
            stale.unlink()  # a write the interrupt cut short: its chunk is not finished

    def _part(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.json"

    def done_chunks(self) -> set[int]:
        """Chunks whose rows are on disk."""
        if not self.parts.exists():
            return set()
        return {int(p.stem.split("-")[1]) for p in self.parts.glob("chunk-*.json")}

    def write_chunk(self, chunk: int, rows: list[dict[str, Any]]) -> None:
        """Record a finished chunk (atomically)."""
        atomic_write(self._part(chunk), json.dumps(rows, allow_nan=True).encode())

    def rows(self) -> list[dict[str, Any]]:
        """Every finished row, in case order."""
        rows = []
        for p in sorted(self.parts.glob("chunk-*.json")) if self.parts.exists() else ():
            rows += json.loads(p.read_text(encoding="utf-8"))
        return sorted(rows, key=lambda r: r["case"])

    def write_tables(self, rows: list[dict[str, Any]]) -> dict[str, Path]:
        """``results.parquet`` and ``results.csv``: every row, the union of columns, missing values empty (null)."""
        from yieldgrasp.extras import load

        pa = load("pyarrow", "sweep", "a sweep's Parquet and CSV tables")
        import pyarrow.csv
        import pyarrow.parquet

        columns = _columns(rows)
        table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
        out = {"parquet": self.folder / "results.parquet", "csv": self.folder / "results.csv"}
        for kind, write in (("parquet", pyarrow.parquet.write_table), ("csv", pyarrow.csv.write_csv)):
            fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=f".results.{kind}.", suffix=".tmp")
            os.close(fd)
            write(table, tmp)  # Arrow writes the shortest text that reads back to the same double
            honour_umask(Path(tmp))
            os.replace(tmp, out[kind])
        return out


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    """The union of the rows' keys, in first-seen order (the inputs first, as every row starts with them)."""
    seen: dict[str, None] = {}
    for r in rows:
        seen.update(dict.fromkeys(r))
    return list(seen)
