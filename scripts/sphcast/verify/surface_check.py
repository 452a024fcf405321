"""Surface tension check (fix sphcast/surface): a 2D square drop relaxes to a circle.

    sphcast surface-check [--ndx 20 40] [--out docs/figures/surface_drop.png]

runs inputs/surface/in.drop (no gravity, laminar viscosity, sigma = 1 N/m, side L = 1 mm) at
each resolution, prints the shape metric and the Laplace-pressure error, and draws the drop
at a few times and the inner pressure against time next to sigma/R. The functions here are
what tests/test_surface.py measures at CI size.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from .. import lammps as make_lammps
from ..io import find_input as find_deck

DECK = "surface/in.drop"
L = 1.0e-3       # the deck's square side (m)
RHO0 = 1000.0
C0 = 15.0


def pressure(rho: np.ndarray) -> np.ndarray:
    """The deck's Tait EOS (gamma 7, pb 0)."""
    B = RHO0 * C0**2 / 7.0
    return B * ((rho / RHO0) ** 7 - 1.0)


def shape(x: np.ndarray, y: np.ndarray, nsec: int = 16) -> dict:
    """Roundness of a 2D particle drop: the outermost particle's distance from the centre in
    each of ``nsec`` angular sectors; ``ratio`` = largest / smallest of them (a square on its
    lattice: 1.41 at 16 sectors, a circle: 1 + O(dx/R)). ``m4`` is the cos/sin 4 theta
    amplitude of those radii relative to their mean (a square: ~0.1, a circle: 0)."""
    cx, cy = x.mean(), y.mean()
    r = np.hypot(x - cx, y - cy)
    th = np.arctan2(y - cy, x - cx)
    sec = np.floor((th + math.pi) / (2 * math.pi) * nsec).astype(int) % nsec
    rmax = np.array([r[sec == k].max() for k in range(nsec)])
    ang = (np.arange(nsec) + 0.5) * 2 * math.pi / nsec - math.pi
    a4 = 2 * np.mean(rmax * np.cos(4 * ang)), 2 * np.mean(rmax * np.sin(4 * ang))
    return {"ratio": float(rmax.max() / rmax.min()), "m4": float(math.hypot(*a4) / rmax.mean()),
            "rmax": rmax}


def inner_pressure(x: np.ndarray, y: np.ndarray, p: np.ndarray, R: float) -> float:
    """Mean pressure of the particles within R/2 of the drop's centre (away from the
    surface layer, whose width is the kernel support)."""
    r = np.hypot(x - x.mean(), y - y.mean())
    return float(p[r < 0.5 * R].mean())


def drop(ndx: int = 20, sigma: float = 1.0, tend: float = 4.0e-3, average: float = 0.25,
         chunk: int = 20, snapshots: tuple = (), procs: int | None = None, **vars) -> dict:
    """Run the square drop to ``tend``; the pressure inside (``inner_pressure``) is averaged
    over the last ``average`` fraction of the run (samples every ``chunk`` steps), the shape
    taken at the end. ``snapshots``: times at which to keep the particle positions.

    Returns R = L/sqrt(pi) (from the drop's area L^2), the Laplace pressure sigma/R, the
    measured inner pressure and its relative error, the shape metrics, the history
    (t, inner pressure) and the snapshots."""
    args = ["-screen", "none", "-log", "none", "-nocite", "-var", "ndx", str(ndx),
            "-var", "sigma", str(sigma), "-var", "steps", "-1"]
    for k, v in vars.items():
        args += ["-var", k, str(v)]
    lmp = make_lammps(args)
    t0 = time.perf_counter()
    lmp.file(str(find_deck(DECK)))    # steps -1: the deck without its run, driven from here
    lmp.command("run 0 post no")
    n = lmp.get_natoms()
    R = L / math.sqrt(math.pi)
    hist, snaps = [], []
    want = sorted(snapshots)

    def state():
        x = np.array(lmp.gather_atoms("x", 1, 3)).reshape(n, 3)
        rho = np.array(lmp.gather_atoms("rho", 1, 1))
        return x[:, 0], x[:, 1], pressure(rho)

    x, y, p = state()
    if want and want[0] <= 0.0:
        snaps.append((0.0, x.copy(), y.copy(), p.copy()))
        want.pop(0)
    samples = []
    while True:
        t = lmp.get_thermo("time")
        if t >= tend:
            break
        lmp.command(f"run {chunk} pre no post no")
        t = lmp.get_thermo("time")
        x, y, p = state()
        pin = inner_pressure(x, y, p, R)
        hist.append((t, pin))
        if t >= (1.0 - average) * tend:
            samples.append(pin)
        while want and t >= want[0]:
            snaps.append((t, x.copy(), y.copy(), p.copy()))
            want.pop(0)
    steps = int(lmp.get_thermo("step"))
    lmp.close()
    wall = time.perf_counter() - t0
    s = shape(x, y)
    plap = float(sigma) / R if vars.get("tension", "yes") == "yes" else 0.0
    pin = float(np.mean(samples))
    return {"ndx": ndx, "R_dx": R / (L / ndx), "sigma": sigma, "R": R, "laplace": plap,
            "p_inner": pin, "p_err": pin / plap - 1.0 if plap else float("nan"),
            "ratio": s["ratio"], "m4": s["m4"], "steps": steps, "wall_s": wall,
            "hist": np.array(hist), "snaps": snaps, "x": x, "y": y, "p": p}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ndx", type=int, nargs="+", default=[20, 40],
                    help="particles across the square side (one run each)")
    ap.add_argument("--tend", type=float, default=4.0e-3)
    ap.add_argument("--diff", default="none",
                    help='density diffusion of pair sphcast, e.g. "molteni 0.1" (default none)')
    ap.add_argument("--out", default="docs/figures/surface_drop.png")
    a = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = (0.0, 0.05e-3, 0.1e-3, 0.2e-3, a.tend)
    runs = []
    for ndx in a.ndx:
        r = drop(ndx, tend=a.tend, snapshots=times, diff=a.diff)
        runs.append(r)
        print(f"ndx {ndx:3d} (R/dx {r['R_dx']:.1f}): shape ratio {r['ratio']:.3f} "
              f"(m4 {r['m4']:.4f}), inner pressure {r['p_inner']:.2f} Pa vs sigma/R "
              f"{r['laplace']:.2f} Pa: error {100 * r['p_err']:+.1f} %  "
              f"({r['steps']} steps, {r['wall_s']:.0f} s)")

    fine = runs[-1]
    fig = plt.figure(figsize=(13, 7))
    ns = len(fine["snaps"])
    vmax = 1.5 * fine["laplace"]
    for k, (t, x, y, p) in enumerate(fine["snaps"]):
        ax = fig.add_subplot(2, ns, k + 1)
        sc = ax.scatter(1e3 * x, 1e3 * y, c=p, s=3, cmap="viridis", vmin=0, vmax=vmax,
                        linewidths=0)
        th = np.linspace(0, 2 * np.pi, 200)
        R = fine["R"]
        ax.plot(1e3 * (x.mean() + R * np.cos(th)), 1e3 * (y.mean() + R * np.sin(th)), "r-",
                lw=0.8)
        ax.set_aspect("equal")
        ax.set_xlim(-0.75, 0.75)
        ax.set_ylim(-0.75, 0.75)
        ax.set_title(f"t = {1e3 * t:.2f} ms", fontsize=9)
        ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=fig.axes[:ns], shrink=0.8, label="P (Pa)")
    ax = fig.add_subplot(2, 1, 2)
    for r in runs:
        hh = r["hist"]
        ax.plot(1e3 * hh[:, 0], hh[:, 1], label=f"ndx {r['ndx']} (R/dx {r['R_dx']:.0f}): "
                f"mean of last quarter {r['p_inner']:.1f} Pa ({100 * r['p_err']:+.1f} %)")
    ax.axhline(fine["laplace"], color="k", ls="--", label=f"sigma/R = {fine['laplace']:.1f} Pa")
    ax.axhspan(0.9 * fine["laplace"], 1.1 * fine["laplace"], color="0.9", zorder=0,
               label="+-10 %")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("mean P, r < R/2 (Pa)")
    ax.legend(fontsize=8, loc="lower right")
    extra = "" if a.diff == "none" else f", diffusion {a.diff}"
    fig.suptitle(f"fix sphcast/surface: 2D square drop, sigma = 1 N/m, L = 1 mm{extra} "
                 "(sphcast surface-check)", fontsize=10)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
