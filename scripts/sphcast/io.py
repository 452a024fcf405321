"""Input and output helpers shared by the sphcast tools.

``write_atomic``: a file written whole or not at all.

``public_path`` / ``public_argv``: what a report or a committed file may say of a path. A
report names the command that made it; an absolute path of the machine that ran it means
nothing on another one, so paths inside the working folder are written relative to it and
others by their last two parts.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

_UMASK = os.umask(0)
os.umask(_UMASK)


def write_atomic(path: Path | str, text: str) -> None:
    """Write a file under a temporary name in the same folder, then rename it into place:
    a reader never sees half a file, an interruption leaves the old one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def public_path(p: str | os.PathLike) -> str:
    """``p`` as a report may print it: relative to the working folder when inside it, the
    last two parts of the path otherwise (never a machine's absolute path)."""
    s = str(p)
    if not os.path.isabs(s):
        return s
    try:
        return os.path.relpath(s, Path.cwd()) if Path(s).resolve().is_relative_to(
            Path.cwd().resolve()) else str(Path(*Path(s).parts[-2:]))
    except ValueError:
        return str(Path(*Path(s).parts[-2:]))


def public_argv(argv: list[str]) -> list[str]:
    """A command line with every absolute path replaced by its ``public_path``."""
    return [public_path(a) if os.path.isabs(a) else a for a in argv]


# ---------------------------------------------------------------------------- LAMMPS output


def read_dump(path: str | os.PathLike) -> dict:
    """One frame of a LAMMPS text dump (``dump custom``, one frame per file): a dict with
    ``step``, ``natoms``, ``box`` ((3, 2) bounds) and one numpy array per column, named as
    the dump names it (``id``, ``x``, ``c_fill[1]``, ...); ``id`` and ``type`` as integers."""
    import numpy as np

    with open(path) as f:
        head = [next(f) for _ in range(9)]
        if not head[0].startswith("ITEM: TIMESTEP") or not head[8].startswith("ITEM: ATOMS"):
            raise ValueError(f"{path}: not a LAMMPS dump frame")
        step = int(head[1])
        n = int(head[3])
        box = np.array([[float(a) for a in head[5 + k].split()[:2]] for k in range(3)])
        names = head[8].split()[2:]
        data = np.loadtxt(f, ndmin=2, max_rows=n) if n else np.zeros((0, len(names)))
    out = {"step": step, "natoms": n, "box": box}
    for k, name in enumerate(names):
        col = data[:, k]
        out[name] = col.astype(np.int64) if name in ("id", "type") else col
    return out


def read_thermo(path: str | os.PathLike) -> list[tuple[list[str], list[list[float]]]]:
    """The thermo blocks of a LAMMPS log: [(column names, rows)], one per run; rows are the
    lines with as many numbers as there are columns."""
    blocks = []
    cols = None
    for line in Path(path).read_text(errors="replace").splitlines():
        w = line.split()
        if w and w[0] == "Step":
            cols = w
            blocks.append((cols, []))
        elif cols and w and w[0] == "Loop":
            cols = None
        elif cols and len(w) == len(cols) and w[0].lstrip("-").isdigit():
            try:
                blocks[-1][1].append([float(a) for a in w])
            except ValueError:
                pass
    return blocks
