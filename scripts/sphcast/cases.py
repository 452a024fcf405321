"""Validation cases with exact solutions, run through the ``lammps`` module.

Each function runs a shipped deck and returns its error against the exact solution, so that
tests, sweeps and benchmarks measure the same thing.
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import lammps as make_lammps
from .bench import find_deck


def taylor_green(style: str = "sphcast", N: int = 100, tend: float = 1.0, chunk: int = 50,
                 **vars) -> dict:
    """2D Taylor-Green vortex (Re = 100, U = 1, c0 = 10) to ``tend``.

    ``style``: ``sphcast`` (inputs/taylor_green/in.taylor_green) or ``stock``
    (in.taylor_green_stock: sph/taitwater/morris + fix sph). ``vars`` are the decks' index
    variables (hfac, kernel, pb, shiftA, cfl for sphcast; sfac for stock).

    Returns the peak-speed error ``max|v| / exp(b t) - 1`` and the error of the mode amplitude
    (least-squares projection of the particle velocities on the exact field) at the time
    reached, plus wall time and step count.
    """
    deck = "taylor_green/in.taylor_green" + ("_stock" if style == "stock" else "")
    args = ["-screen", "none", "-log", "none", "-nocite", "-var", "N", str(N)]
    for k, v in vars.items():
        args += ["-var", k, str(v)]
    lmp = make_lammps(args)
    lmp.file(str(find_deck(deck)))
    t0 = time.perf_counter()
    while lmp.get_thermo("time") < tend - 1e-12:
        lmp.command(f"run {chunk} pre no post no")
    wall = time.perf_counter() - t0
    t = lmp.get_thermo("time")
    steps = int(lmp.get_thermo("step"))
    n = lmp.get_natoms()
    x = np.array(lmp.gather_atoms("x", 1, 3)).reshape(n, 3)
    v = np.array(lmp.gather_atoms("v", 1, 3)).reshape(n, 3)
    lmp.close()
    X, Y = x[:, 0], x[:, 1]
    ue = -np.cos(2 * np.pi * X) * np.sin(2 * np.pi * Y)
    ve = np.sin(2 * np.pi * X) * np.cos(2 * np.pi * Y)
    decay = math.exp(-8 * math.pi**2 / 100.0 * t)
    amp = float((v[:, 0] * ue + v[:, 1] * ve).sum() / (ue * ue + ve * ve).sum())
    vmax = float(np.sqrt((v[:, :2] ** 2).sum(1)).max())
    return {"style": style, "N": N, "t": t, "steps": steps, "wall_s": wall,
            "vmax": vmax, "exact": decay, "vmax_err": vmax / decay - 1.0,
            "amp_err": amp / decay - 1.0, **{k: v for k, v in vars.items()}}
