"""``sphcast batch SWEEP.toml``: parameter sweeps over decks (placeholder, see issue 6)."""

from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("batch", help="run a parameter sweep (SWEEP.toml)")
    p.add_argument("sweep")


def main(args) -> int:
    print("sphcast batch: error: not implemented yet")
    return 1
