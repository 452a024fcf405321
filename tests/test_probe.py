"""compute sphcast/probe: pressure gauges and free-surface levels in the resting tank
(against p = rho0 g (H - y) and the water depth H), the same readings on 1 and 2 ranks,
and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import INPUTS, expect_error, run_lmp_cli

HYDRO = INPUTS / "hydrostatic" / "in.hydrostatic"
H, NDX = 0.9, 30
DX = H / NDX
# gauges on the tank's centre line at 0.1-0.9 of the depth, one on the left wall's face
# (half a spacing inside the fluid, as an experiment's transducer sits flush with the wall),
# one in the air above the water, and two level lines (the middle and near the right wall)
YS = [0.1 * H, 0.3 * H, 0.5 * H, 0.7 * H, 0.9 * H]
DIAG = """
compute probe water sphcast/probe {points} point 1.0 1.2 0 level 1.0 0 0 y 1.0 level 1.9 0 0 y 1.0
fix     gauges all ave/time 1 1 {every} c_probe[*] file {out}/gauges.txt mode vector
fix     levels all ave/time 1 1 {every} c_probe[1] c_probe[2] file {out}/levels.txt
fix     window all ave/time 4 50 {every} c_probe[*] file {out}/window.txt mode vector
"""


def points():
    return " ".join([f"point 1.0 {y:.6g} 0" for y in YS] + [f"point {DX / 2:.6g} {0.3 * H:.6g} 0"])


def read_blocks(path):
    """fix ave/time mode vector: (step, rows) blocks."""
    blocks, cur = [], None
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        w = line.split()
        if len(w) == 2:
            cur = (int(w[0]), [])
            blocks.append(cur)
        else:
            cur[1].append([float(c) for c in w[1:]])
    return [(s, np.array(r)) for s, r in blocks]


def run_tank(tmp_path, nprocs, tend=2.5, model="adami"):
    out = tmp_path / f"np{nprocs}"
    out.mkdir()
    every = 200
    (out / "diag.lmp").write_text(DIAG.format(points=points(), every=every, out=out))
    run_lmp_cli(HYDRO, {"ndx": NDX, "tend": tend, "model": model, "diag": out / "diag.lmp"},
                nprocs=nprocs, cwd=out)
    return out


@pytest.fixture(scope="module")
def tank(tmp_path_factory):
    return run_tank(tmp_path_factory.mktemp("probe"), 1)


def test_gauges_read_the_hydrostatic_pressure(tank):
    """At rest (t = 2.5, gravity on since t = 1; adami wall, cubic at 1.2 dx, H/30): every
    submerged gauge within 1 % of rho0 g H of rho0 g (H - y) (measured: 0.5 %), the wall
    gauge too; the gauge in the air reads dry (Shepard sum 0, every value 0); the velocity
    below 1 % of sqrt(g H)."""
    step, g = read_blocks(tank / "gauges.txt")[-1]
    p, v, rho, S = g[:, 0], g[:, 1:4], g[:, 4], g[:, 5]
    exact = np.array([H - y for y in YS] + [H - 0.3 * H])     # rho0 = g = 1
    err = np.abs(p[:6] - exact) / H
    print("\ngauge p:", np.round(p, 4), "exact:", np.round(exact, 4), "err/H:", np.round(err, 4))
    assert err.max() < 0.01
    # against the level gauge's depth (the column is 0.5 % shorter, compressed by its weight):
    # the readings are the hydrostatic pressure under the surface the level gauge sees
    lev = float(open(tank / "levels.txt").read().split()[-2])
    below = np.array([lev - y for y in YS] + [lev - 0.3 * H])
    assert np.abs(p[:6] - below).max() / H < 0.005
    assert np.all(S[[0, 1, 2, 3]] > 0.95) and 0.3 < S[5] < 0.8    # the wall gauge: half a kernel
    assert S[6] == 0 and np.all(g[6, :] == 0)                        # in the air
    assert np.abs(v[:6]).max() < 0.01 * np.sqrt(H)
    assert np.all(np.abs(rho[[0, 1, 2, 3]] - 1.0) < 0.015)


def test_levels_read_the_water_depth(tank):
    """The free-surface level on two vertical lines: within half a spacing of H, the first
    lattice row's centre at y = dx/2 and the top one at H - dx/2 (the fluid fills half a
    kernel at about the top row's centre plus the Shepard tail)."""
    rows = [l.split() for l in open(tank / "levels.txt") if not l.startswith("#")]
    last = [float(c) for c in rows[-1][1:]]
    print("\nlevels:", last, "H:", H)
    assert all(abs(z - H) < 0.5 * DX for z in last)
    first = [float(c) for c in rows[0][1:]]              # step 0: the lattice as created
    assert all(abs(z - H) < 0.5 * DX for z in first)


def test_window_average_is_the_mean_of_the_samples(tank):
    """fix ave/time over a window of 50 samples every 4 steps: the documented way to
    average a gauge; at rest it agrees with the instantaneous reading within 0.5 % of
    rho0 g H."""
    (_, a), (_, b) = read_blocks(tank / "window.txt")[-1], read_blocks(tank / "gauges.txt")[-1]
    assert np.abs(a[:5, 0] - b[:5, 0]).max() < 0.005 * H


def test_two_ranks_read_the_same(tank, tmp_path):
    """The tank on 2 ranks to t = 0.5 reads the same gauges and levels as 1 rank to 1e-9
    (the sums run over each rank's own particles and are added across ranks)."""
    one, two = run_tank(tmp_path, 1, tend=0.5), run_tank(tmp_path, 2, tend=0.5)
    g1, g2 = read_blocks(one / "gauges.txt"), read_blocks(two / "gauges.txt")
    assert len(g1) == len(g2) > 2
    for (s1, a), (s2, b) in zip(g1, g2):
        assert s1 == s2
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    l1 = np.loadtxt(one / "levels.txt")
    l2 = np.loadtxt(two / "levels.txt")
    np.testing.assert_allclose(l1, l2, rtol=0, atol=1e-9)


BOX = ["units si", "dimension 2", "atom_style sph", "boundary p p p",
       "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 1 box", "mass 1 1e-3"]
PAIR = ["pair_style sphcast kernel cubic diffusion none", "pair_coeff * * 1000 10 1e-3 0.0012"]


@pytest.mark.parametrize("args,words", [
    ("", ["compute sphcast/probe", "no gauge"]),
    ("point 1 2", ["compute sphcast/probe", "point needs X Y Z"]),
    ("point 1 2 z", ["compute sphcast/probe", "point Z", "z", "not a number"]),
    ("level 0 0 0 w 1", ["compute sphcast/probe", "AXIS w"]),
    ("level 0 0 0 z 1", ["compute sphcast/probe", "AXIS z", "2D"]),
    ("level 0 0 0 y -1", ["compute sphcast/probe", "level L -1"]),
    ("point 0 0 0 spacing 0", ["compute sphcast/probe", "spacing 0"]),
    ("point 0 0 0 gauge 1", ["compute sphcast/probe", "unknown keyword gauge"]),
])
def test_bad_input_names_the_word(args, words):
    expect_error(BOX + PAIR + [f"compute p all sphcast/probe {args}"], words)


def test_needs_pair_sphcast():
    expect_error(BOX + ["pair_style zero 0.002", "pair_coeff * *",
                        "compute p all sphcast/probe point 0 0 0", "run 0"],
                 ["compute sphcast/probe", "requires pair_style sphcast"])
