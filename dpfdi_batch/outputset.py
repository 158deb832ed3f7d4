"""The files of one run as a set: staged in a folder beside their final place, then renamed into it with the
summary last, so a reader that sees a summary sees the whole set, and on any error nothing of the set is left."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from .logio.writer import write_bytes_atomic


def staged_prefix(stem: str) -> str:
    """How the names of a run's staged files and folders in the output folder begin (never a final output's)."""
    return f".{stem}."


def drop_staged(out_dir: Path, stem: str) -> None:
    """Remove what a run of `stem` that was stopped mid-way left staged in `out_dir` (its probe, its staging
    folder); the caller makes sure that run is over."""
    prefix = staged_prefix(stem)
    for p in Path(out_dir).iterdir():  # not glob: a stem may hold [ or *
        if not p.name.startswith(prefix):
            continue
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


class OutputSet:
    """The staged files of one log's run (`stem`), in the order they were added; use as a context manager."""

    def __init__(self, out_dir: Path, stem: str) -> None:
        self.out_dir, self.stem = Path(out_dir), stem
        self.stage = Path(tempfile.mkdtemp(dir=self.out_dir, prefix=f"{staged_prefix(stem)}staging-"))
        self.names: list[str] = []

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, *_exc) -> None:
        shutil.rmtree(self.stage, ignore_errors=True)

    def path(self, suffix: str) -> Path:
        """Where the file `<stem>.<suffix>` is staged (written by the caller, then `add`ed)."""
        return self.stage / f"{self.stem}.{suffix}"

    def add(self, name: str) -> None:
        """Count a file staged under `name` in the set (once)."""
        if name not in self.names:
            self.names.append(name)

    def write(self, suffix: str, data: bytes) -> None:
        """Stage `<stem>.<suffix>` and count it in the set."""
        write_bytes_atomic(self.path(suffix), data)
        self.add(self.path(suffix).name)

    def commit(self, summary: bytes) -> Path:
        """Stage the summary, then move every file of the set into place, the summary last; its final path."""
        path = self.out_dir / f"{self.stem}.summary.json"
        write_bytes_atomic(self.stage / path.name, summary)
        for name in [*self.names, path.name]:
            os.replace(self.stage / name, self.out_dir / name)
        return path
