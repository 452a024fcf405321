"""MPI is the scale-out path: the hydrostatic tank and the dam break on 1 rank, on 2 ranks
(2 x 1 grid) and on 2 ranks (1 x 2 grid) give the same step-0 forces to 1e-12 and the same
100-step trajectories to 1e-9 (the wheel's lmp under the MPICH wheel's mpirun).

tests/test_momentum.py compares 1 and 2 ranks on a periodic block without walls,
tests/test_wall.py the tank's positions after 100 steps on one grid; here both decks of the
issue, both grids, forces at step 0 and positions and velocities after 100 steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import INPUTS, run_lmp_cli

CASES = {
    # 2D tank 2 x 1, H/dx = 15 (H = 0.9): 30 x 15 water particles, 3 wall layers, Adami wall
    "hydrostatic": (INPUTS / "hydrostatic" / "in.hydrostatic",
                    dict(ndx=15, steps=100, model="adami"), 2.0),
    # 2D dam break a/dx = 10: 10 x 20 water particles, Adami wall, molteni diffusion
    "dambreak": (INPUTS / "dambreak" / "in.dambreak", dict(ndx=10, steps=100), 5.0 * 0.05715),
}
GRIDS = ["2 1 1", "1 2 1"]


def read_dump_frames(path: Path) -> list[dict[str, np.ndarray]]:
    """Every snapshot of a LAMMPS text dump ('custom' columns), rows sorted by id."""
    from sphcast.io import read_dump_frames as frames

    return frames(path, sort=True)


def run(tmp_path: Path, case: str, nprocs: int, procs: str):
    deck, v, _ = CASES[case]
    name = f"{case}_{nprocs}_{procs.replace(' ', '')}"
    cwd = tmp_path / name
    cwd.mkdir()
    p = run_lmp_cli(deck, dict(v, procs=procs, dump="traj", dumpevery=1), nprocs=nprocs,
                    cwd=cwd, timeout=300)
    frames = read_dump_frames(cwd / "traj")
    assert len(frames) == v["steps"] + 1, f"{name}: expected a dump at every step"
    # both ranks own particles: the comparison is of a real decomposition
    nloc = next(s for s in p.stdout.splitlines() if s.startswith("Nlocal:")).split()
    assert float(nloc[nloc.index("min") - 1]) > 0
    return frames


def vec(frame, names):
    return np.column_stack([frame[k] for k in names])


@pytest.mark.parametrize("case", list(CASES))
def test_two_ranks_match_one(tmp_path, case):
    """Forces identical to 1e-12 at step 0 and at step 1 (the tank starts at rest with its
    gravity ramped from zero: its step-0 forces are exactly zero), positions within 1e-9 of
    the tank size and velocities within 1e-9 of their largest value after 100 steps."""
    size = CASES[case][2]
    a = run(tmp_path, case, 1, "* * *")
    assert np.abs(vec(a[-1], "xy") - vec(a[0], "xy")).max() > 1e-6 * size    # the run moved it
    assert np.abs(vec(a[1], ("fx", "fy"))).max() > 0
    for procs in GRIDS:
        b = run(tmp_path, case, 2, procs)
        assert all(np.array_equal(p["id"], q["id"]) for p, q in zip(a, b))
        # the same particles behind each ID at the start
        assert np.array_equal(vec(a[0], "xyz"), vec(b[0], "xyz"))
        for step in (0, 1):
            fa, fb = vec(a[step], ("fx", "fy", "fz")), vec(b[step], ("fx", "fy", "fz"))
            assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max(), (procs, step)
        xa, xb = vec(a[-1], "xyz"), vec(b[-1], "xyz")
        assert np.abs(xa - xb).max() <= 1e-9 * size, procs
        va, vb = vec(a[-1], ("vx", "vy", "vz")), vec(b[-1], ("vx", "vy", "vz"))
        assert np.abs(va - vb).max() <= 1e-9 * np.abs(va).max(), procs
