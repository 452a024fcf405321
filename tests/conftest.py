"""Shared helpers: real LAMMPS through the sphcast package, real MPI through the MPICH wheel."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sphcast

ROOT = Path(__file__).resolve().parents[1]
INPUTS = ROOT / "inputs"
DECKS = Path(__file__).resolve().parent / "decks"


def lmp(vars: dict | None = None, log: str = "none"):
    """A LAMMPS instance with the plugin loaded and the given index variables."""
    args = ["-screen", "none", "-log", log, "-nocite"]
    for k, v in (vars or {}).items():
        args += ["-var", str(k), str(v)]
    return sphcast.lammps(args)


def gather(l, name: str, count: int) -> np.ndarray:
    """Per-atom array sorted by atom ID (gather_atoms returns ID order)."""
    n = l.get_natoms()
    a = np.array(l.gather_atoms(name, 1, count), dtype=float)
    return a.reshape(n, count) if count > 1 else a


def expect_error(commands: list[str], words: list[str], vars: dict | None = None):
    """Run commands; the LAMMPS error raised must contain every word. Returns the message."""
    l = lmp(vars)
    with pytest.raises(Exception) as exc:
        for c in commands:
            l.command(c)
    msg = str(exc.value)
    for w in words:
        assert w in msg, f"error message {msg!r} lacks {w!r}"
    l.close()
    return msg


def mpirun() -> str:
    exe = Path(sys.executable).parent / "mpirun"
    if exe.exists():
        return str(exe)
    found = shutil.which("mpirun")
    if not found:
        pytest.fail("mpirun of the MPICH wheel not found")
    return found


def run_lmp_cli(deck: Path, vars: dict, nprocs: int = 1, cwd: Path | None = None,
                extra: list[str] | None = None, timeout: int = 600) -> subprocess.CompletedProcess:
    """Run the wheel's lmp binary (under mpirun for nprocs > 1) with the plugin on its path."""
    cmd = sphcast.lmp_command() + ["-in", str(deck), "-nocite"]
    for k, v in vars.items():
        cmd += ["-var", str(k), str(v)]
    cmd += extra or []
    if nprocs > 1:
        cmd = [mpirun(), "-np", str(nprocs)] + cmd
    p = subprocess.run(cmd, cwd=cwd, env=sphcast.lmp_env(), capture_output=True, text=True,
                       timeout=timeout)
    if p.returncode != 0:
        raise AssertionError(f"lmp failed ({p.returncode}):\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return p


def read_dump_sorted(path: Path) -> dict[str, np.ndarray]:
    """A LAMMPS text dump (one snapshot, 'custom' columns), rows sorted by id."""
    from sphcast.io import read_dump

    return read_dump(path, sort=True)
