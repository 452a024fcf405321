"""``sphcast run DECK``: run a LAMMPS deck with the plugin loaded, through the lammps module."""

from __future__ import annotations

import sys

from . import lammps as make_lammps


def run_deck(deck: str, vars: dict[str, str], log: str = "log.lammps") -> int:
    args = ["-log", log]
    for k, v in vars.items():
        args += ["-var", k, v]
    lmp = make_lammps(args)
    try:
        lmp.file(deck)
    except Exception as e:    # LAMMPS already printed its ERROR line to the screen and log
        print(f"sphcast run: error: {deck}: {str(e).splitlines()[0]}", file=sys.stderr)
        return 1
    finally:
        lmp.close()
    return 0
