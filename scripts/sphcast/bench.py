"""Pair-loop benchmark: sphcast against stock ``sph/taitwater/morris`` on the same block.

Runs ``inputs/bench/in.bench_block`` (3D periodic block, ~100k particles, perturbed density,
same support radius and neighbour lists for both styles) several times each, alternating the
styles so that machine noise hits both alike, and reports the median Pair time per pair
(pairs inside the support, counted once) and per particle-step. Writes docs/performance.md.

    python -m sphcast.bench [--n 46] [--repeat 5] [--steps 20] [--out docs/performance.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import lammps as make_lammps

ROOT = Path(__file__).resolve().parents[2]  # the source tree when run from it


def find_deck(name: str) -> Path:
    """A deck under inputs/ of the source tree (or the current folder's inputs/)."""
    for base in (Path.cwd() / "inputs", ROOT / "inputs", Path(__file__).resolve().parent / "inputs"):
        p = base / name
        if p.exists():
            return p
    raise FileNotFoundError(f"inputs/{name} not found (run from the sphcast source tree)")


def _pair_time(logfile: str) -> float:
    txt = Path(logfile).read_text()
    m = re.findall(r"^Pair\s*\|\s*([0-9.eE+-]+)", txt, re.M)
    if not m:
        raise RuntimeError(f"no Pair timing in {logfile}")
    return float(m[-1])


def count_pairs(x: np.ndarray, box: np.ndarray, cut: float) -> int:
    from scipy.spatial import cKDTree

    t = cKDTree(np.mod(x, box), boxsize=box)
    return len(t.query_pairs(cut * (1 - 1e-12)))


def run_once(style: str, n: int, steps: int, kernel: str, hfac: float, tmp: str):
    log = os.path.join(tmp, f"log.{style}")
    lmp = make_lammps(["-screen", "none", "-log", log, "-nocite",
                       "-var", "style", style, "-var", "n", str(n), "-var", "steps", str(steps),
                       "-var", "kernel", kernel, "-var", "hfac", str(hfac)])
    lmp.file(str(find_deck("bench/in.bench_block")))
    natoms = lmp.get_natoms()
    x = np.array(lmp.gather_atoms("x", 1, 3)).reshape(natoms, 3)
    box = np.array([n * 0.001] * 3)
    lmp.close()
    return _pair_time(log), natoms, x, box


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=46, help="particles per side (46^3 = 97,336)")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--hfac", type=float, default=1.2, help="h/dx (support 2h)")
    ap.add_argument("--kernels", default="wendland,cubic")
    ap.add_argument("--out", default="docs/performance.md")
    a = ap.parse_args(argv)

    cut = 2.0 * a.hfac * 0.001
    kernels = a.kernels.split(",")
    times: dict[str, list[float]] = {k: [] for k in ["stock"] + kernels}
    npairs = natoms = None
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeat):
            for style in ["stock"] + kernels:
                st = "stock" if style == "stock" else "sphcast"
                kern = kernels[0] if style == "stock" else style
                t, natoms, x, box = run_once(st, a.n, a.steps, kern, a.hfac, tmp)
                if npairs is None:
                    npairs = count_pairs(x, box, cut)
                times[style].append(t)
                print(f"repeat {r + 1}/{a.repeat} {style:9s} Pair {t:.3f} s", flush=True)

    rows = []
    med_stock = statistics.median(times["stock"])
    for style, ts in times.items():
        med = statistics.median(ts)
        ns_pair = med / (a.steps * npairs) * 1e9
        ns_atom = med / (a.steps * natoms) * 1e9
        rows.append((style, med, ns_pair, ns_atom, med / med_stock))
    label = {"stock": "stock `sph/taitwater/morris` (Lucy)"}
    lines = [
        "# Performance",
        "",
        "## Pair loop: sphcast against stock, same block, same lists",
        "",
        f"3D periodic block of {natoms:,} particles (dx = 1 mm, perturbed density, random",
        f"velocities 0.01 m/s), support radius {a.hfac * 2:.1f} dx for both styles (sphcast h = {a.hfac} dx,",
        f"stock cutoff 2h), {npairs:,} pairs inside the support ({2 * npairs / natoms:.1f} neighbours",
        f"per particle), {a.steps} steps, median of {a.repeat} runs alternating the styles.",
        "Time is LAMMPS' `Pair` section (force loop only; neighbour lists and integration apart).",
        "",
        "| pair style | median Pair time (s) | ns per pair | ns per particle-step | ratio to stock |",
        "|---|---|---|---|---|",
    ]
    for style, med, nsp, nsa, ratio in rows:
        name = label.get(style, f"`sphcast kernel {style}`")
        lines.append(f"| {name} | {med:.3f} | {nsp:.2f} | {nsa:.1f} | {ratio:.2f} |")
    lines += [
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()},",
        f"measured {time.strftime('%Y-%m-%d')} (1 MPI rank). The machine is shared: compare the ratios,",
        "which come from runs interleaved in one session, more than the absolute figures.",
        "",
        "Made by: `python -m sphcast.bench` (options: `--n`, `--repeat`, `--steps`, `--hfac`).",
        "",
    ]
    out = Path(a.out)
    old = out.read_text() if out.exists() else ""
    # keep sections written by other benchmarks (after a line '<!-- more -->')
    tail = old.split("<!-- more -->", 1)[1] if "<!-- more -->" in old else ""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + ("\n<!-- more -->" + tail if tail else ""))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
