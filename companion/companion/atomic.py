"""Results written whole or not at all: into a temporary name beside the
target, moved into place (``os.replace``, atomic on one file system) only
once complete. A command that fails half way, or is stopped, leaves the
previous file -- or none -- and never a truncated one that a later reader
takes for a result."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str | None = None):
    """Yields a temporary path to write; on success it becomes ``path``.
    ``suffix``: the temporary name's ending (some writers add or check one:
    numpy's ``savez`` appends ``.npz`` to a name without it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{suffix if suffix is not None else path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
