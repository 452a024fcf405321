"""The ``sphcast`` command line."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="sphcast", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run a LAMMPS deck with the sphcast plugin loaded")
    r.add_argument("deck")
    r.add_argument("-var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    r.add_argument("-log", default="log.lammps")
    sub.add_parser("plugin-dir", help="print the folder holding sphcastplugin.so")
    a = p.parse_args(argv)
    if a.cmd == "plugin-dir":
        from . import plugin_dir

        print(plugin_dir())
        return 0
    if a.cmd == "run":
        from .run import run_deck

        return run_deck(a.deck, dict(a.var), log=a.log)
    return 1


if __name__ == "__main__":
    sys.exit(main())
