"""Input and output helpers shared by the sphcast tools.

``write_atomic``: a file written whole or not at all.

``find_input``: a file of the shipped ``inputs/`` (decks, sweeps, cases).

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


_PKG = Path(__file__).resolve().parent       # the package (installed: inputs/ inside it)
_TREE = _PKG.parents[1]                        # the source tree, when run from it


def find_input(name: str) -> Path:
    """``inputs/NAME``: from the working folder's inputs/, the source tree's, or the copy
    installed with the package, the first that has it."""
    for base in (Path.cwd() / "inputs", _TREE / "inputs", _PKG / "inputs"):
        p = base / name
        if p.exists():
            return p
    raise FileNotFoundError(f"inputs/{name} not found (in the working folder, the source tree "
                            "or the installed package)")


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


def read_dump_frames(path: str | os.PathLike, sort: bool = False) -> list[dict]:
    """Every frame of a LAMMPS text dump (``dump custom``): dicts with ``step``, ``natoms``,
    ``box`` ((3, 2) bounds) and one numpy array per column, named as the dump names it
    (``id``, ``x``, ``c_fill[1]``, ...; ``id`` and ``type`` as integers); ``sort``: rows in
    id order."""
    import numpy as np

    frames = []
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                break
            if not line.startswith("ITEM: TIMESTEP"):
                if line.strip():
                    raise ValueError(f"{path}: not a LAMMPS dump (found {line.strip()[:40]!r})")
                continue
            head = [line] + [f.readline() for _ in range(8)]
            if not head[8].startswith("ITEM: ATOMS"):
                raise ValueError(f"{path}: not a LAMMPS dump frame")
            n = int(head[3])
            box = np.array([[float(a) for a in head[5 + k].split()[:2]] for k in range(3)])
            names = head[8].split()[2:]
            rows = [f.readline() for _ in range(n)]
            data = (np.loadtxt(rows, ndmin=2) if n else np.zeros((0, len(names))))
            if sort and n and "id" in names:
                data = data[np.argsort(data[:, names.index("id")], kind="stable")]
            d = {"step": int(head[1]), "natoms": n, "box": box}
            for k, name in enumerate(names):
                col = data[:, k]
                d[name] = col.astype(np.int64) if name in ("id", "type") else col
            frames.append(d)
    if not frames:
        raise ValueError(f"{path}: no dump frame")
    return frames


def read_dump(path: str | os.PathLike, sort: bool = False, frame: int = -1) -> dict:
    """One frame (default the last) of a LAMMPS text dump; see read_dump_frames."""
    return read_dump_frames(path, sort)[frame]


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


def loop_time(log: str | os.PathLike) -> float:
    """The sum of the "Loop time of ..." lines of a LAMMPS log (s): the time its runs took,
    over every run a resumed job appended to it."""
    import re

    return sum(float(m) for m in re.findall(r"^Loop time of ([0-9.eE+-]+)",
                                            Path(log).read_text(errors="replace"), re.M))
