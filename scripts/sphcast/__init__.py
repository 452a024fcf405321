"""sphcast: weakly compressible SPH for casting mould filling, as a LAMMPS plugin.

``plugin_dir()`` is the ``lammps.plugins`` entry point (the ``lmp`` launcher puts it on
``LAMMPS_PLUGIN_PATH``); ``lammps(...)`` returns a ready :class:`lammps.lammps` with the
MPI library found and the plugin loaded, for Python-driven runs.
"""

from __future__ import annotations

import ctypes
import os
from importlib import metadata
from pathlib import Path

__version__ = "0.1.0"

_HERE = Path(__file__).resolve().parent


def plugin_dir() -> str:
    """Folder holding ``sphcastplugin.so`` (the ``lammps.plugins`` entry point).

    ``SPHCAST_PLUGIN_DIR`` in the environment points it at another build (development)."""
    return os.environ.get("SPHCAST_PLUGIN_DIR") or str(_HERE / "lib")


def plugin_path() -> str:
    """Full path of the plugin shared object."""
    return os.path.join(plugin_dir(), "sphcastplugin.so")


def mpi_lib_dir() -> str | None:
    """Folder of ``libmpi.so.12`` from the MPICH wheel, or None when it is not installed."""
    try:
        for f in metadata.files("mpich") or []:
            if "libmpi.so" in str(f):
                return str(Path(f.locate()).parent)
    except metadata.PackageNotFoundError:
        pass
    return None


_mpi_loaded = False


def load_mpi() -> None:
    """Load the MPICH wheel's libmpi globally so that liblammps (and the plugin) resolve it.

    The bare ``lammps`` module does not do this itself (only the ``lmp`` launcher does,
    through LD_LIBRARY_PATH, which a running process cannot change for itself).
    """
    global _mpi_loaded
    if _mpi_loaded:
        return
    d = mpi_lib_dir()
    if d is not None:
        lib = os.path.join(d, "libmpi.so.12")
        if os.path.exists(lib):
            ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
    _mpi_loaded = True


def lammps(cmdargs: list[str] | None = None, **kwargs):
    """A :class:`lammps.lammps` instance with the sphcast plugin loaded.

    ``cmdargs`` and ``kwargs`` go to ``lammps.lammps``; by default the screen output is
    off and the log goes nowhere (pass ``cmdargs`` to change that).
    """
    load_mpi()
    import lammps as _lammps

    if cmdargs is None:
        cmdargs = ["-screen", "none", "-log", "none", "-nocite"]
    lmp = _lammps.lammps(cmdargs=list(cmdargs), **kwargs)
    lmp.command(f"plugin load {plugin_path()}")
    return lmp


def lmp_command() -> list[str]:
    """Command line prefix that runs the LAMMPS executable with the plugin on its path."""
    import lammps as _lammps

    return [os.path.join(os.path.dirname(_lammps.__file__), "lmp")]


def mpirun() -> str:
    """The MPICH wheel's ``mpirun`` (beside the Python executable), or the one on PATH;
    FileNotFoundError when there is none. Every tool that launches ranks uses this one."""
    import shutil
    import sys

    exe = Path(sys.executable).parent / "mpirun"
    if exe.exists():
        return str(exe)
    found = shutil.which("mpirun")
    if not found:
        raise FileNotFoundError("mpirun not found (beside the Python executable or on PATH)")
    return found


def lmp_env(env: dict | None = None) -> dict:
    """Environment for running the wheel's ``lmp`` binary (or ``mpirun ... lmp``) directly."""
    e = dict(os.environ if env is None else env)
    d = mpi_lib_dir()
    if d:
        e["LD_LIBRARY_PATH"] = ":".join(x for x in (e.get("LD_LIBRARY_PATH", ""), d) if x)
    old = e.get("LAMMPS_PLUGIN_PATH", "")
    e["LAMMPS_PLUGIN_PATH"] = ":".join(x for x in (plugin_dir(), old) if x)
    return e
