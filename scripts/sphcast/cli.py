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
    from .mould import add_parser as _add_mould

    _add_mould(sub)
    from .fill import add_parser as _add_fill

    _add_fill(sub)
    from .batch import add_parser as _add_batch

    _add_batch(sub)
    ps = sub.add_parser("plate-stl", help="write the bottom-gated plate cavity (STL, metres)")
    ps.add_argument("-o", "--output", default="plate.stl")
    ps.add_argument("--dim", nargs=2, action="append", default=[], metavar=("NAME", "MM"),
                    help="override a named dimension in mm (see sphcast.plate.DEFAULTS)")
    a = p.parse_args(argv)
    if a.cmd == "plugin-dir":
        from . import plugin_dir

        print(plugin_dir())
        return 0
    if a.cmd == "run":
        from .run import run_deck

        return run_deck(a.deck, dict(a.var), log=a.log)
    if a.cmd == "mould":
        from .mould import main as mould_main

        return mould_main(a)
    if a.cmd == "fill":
        from .fill import main as fill_main

        return fill_main(a)
    if a.cmd == "batch":
        from .batch import main as batch_main

        return batch_main(a)
    if a.cmd == "plate-stl":
        from .plate import write_plate_stl

        try:
            dims = {k: float(v) for k, v in a.dim}
            write_plate_stl(a.output, **dims)
        except (ValueError, OSError) as e:
            print(f"sphcast plate-stl: error: {e}", file=sys.stderr)
            return 1
        return 0
    return 1


if __name__ == "__main__":
    sys.exit(main())
