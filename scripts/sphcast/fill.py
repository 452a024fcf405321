"""``sphcast fill CASE_DIR``: the casting main job (work in progress)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("fill", help="run a casting fill case and make its pictures")
    p.add_argument("case")


def main(args) -> int:
    print("sphcast fill: error: not implemented yet")
    return 1
