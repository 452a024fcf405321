"""The ``sphcast`` command line: every tool a subcommand, registered in one table.

``sphcast SUBCOMMAND --help`` gives each one's options. The report tools (bench, validate,
refine, stability, report, thermal-check, surface-check, ab-check, ...) keep their own parsers
(each module's ``main(argv)``); the table REPORTS below names them.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: Report tools: subcommand -> (module with main(argv), one-line help). Their arguments pass
#: through to the module's own parser.
REPORTS = {
    "bench": ("sphcast.verify.bench", "pair-loop, effect and casting benchmarks (docs/performance.md)"),
    "validate": ("sphcast.verify.validate", "physics cases against exact solutions (docs/validation.md)"),
    "refine": ("sphcast.verify.refine", "the Martin & Moyce dam break under refinement"),
    "stability": ("sphcast.verify.stability", "the stability suite (docs/stability.md)"),
    "report": ("sphcast.sweep.report", "accuracy against cost per sweep (docs/accuracy-cost.md)"),
    "thermal-check": ("sphcast.verify.thermal_check", "fix sphcast/thermal against exact solutions"),
    "surface-check": ("sphcast.verify.surface_check", "fix sphcast/surface: the square drop"),
    "ab-check": ("sphcast.verify.abcheck", "two plugin builds give the same answers (plate, dam break)"),
    "ab-restart": ("sphcast.verify.ab_restart", "A/B timing of plugin builds on a restart of the plate fill"),
    "scaling": ("sphcast.verify.scaling", "strong scaling of the plate fill, 1 against N ranks"),
    "mound-compare": ("sphcast.casting.mound_compare", "the plate's mound over the ingate across runs (a figure)"),
}


def _run(a) -> int:
    from .run import run_deck

    return run_deck(a.deck, dict(a.var), log=a.log)


def _plugin_dir(a) -> int:
    from . import plugin_dir

    print(plugin_dir())
    return 0


def _plate_stl(a) -> int:
    from .casting.plate import write_plate_stl

    try:
        dims = {k: float(v) for k, v in a.dim}
        write_plate_stl(a.output, **dims)
    except (ValueError, OSError) as e:
        print(f"sphcast plate-stl: error: {e}", file=sys.stderr)
        return 1
    return 0


def _module_main(module: str, func: str = "main"):
    def call(a) -> int:
        return getattr(importlib.import_module(module), func)(a)
    return call


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sphcast", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True, metavar="SUBCOMMAND")
    from .sweep.batch import add_parser as add_batch
    from .casting.fill import add_parser as add_fill
    from .casting.mould import add_parser as add_mould

    add_fill(sub)
    sub.choices["fill"].set_defaults(func=_module_main("sphcast.casting.fill"))
    add_mould(sub)
    sub.choices["mould"].set_defaults(func=_module_main("sphcast.casting.mould"))
    add_batch(sub)
    sub.choices["batch"].set_defaults(func=_module_main("sphcast.sweep.batch"))
    r = sub.add_parser("run", help="run a LAMMPS deck with the sphcast plugin loaded")
    r.add_argument("deck")
    r.add_argument("-var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"))
    r.add_argument("-log", default="log.lammps")
    r.set_defaults(func=_run)
    ps = sub.add_parser("plate-stl", help="write the bottom-gated plate cavity (STL, metres)")
    ps.add_argument("-o", "--output", default="plate.stl")
    ps.add_argument("--dim", nargs=2, action="append", default=[], metavar=("NAME", "MM"),
                    help="override a named dimension in mm (see sphcast.casting.plate.DEFAULTS)")
    ps.set_defaults(func=_plate_stl)
    sub.add_parser("plugin-dir", help="print the folder holding sphcastplugin.so").set_defaults(
        func=_plugin_dir)
    for name, (module, helptext) in REPORTS.items():
        sub.add_parser(name, help=helptext, add_help=False, prefix_chars="\0")
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in REPORTS:
        # the report tools parse their own arguments (and --help)
        return int(importlib.import_module(REPORTS[argv[0]][0]).main(argv[1:]) or 0)
    a = parser().parse_args(argv)
    return a.func(a)


if __name__ == "__main__":
    sys.exit(main())
