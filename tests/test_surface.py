"""fix sphcast/surface: surface tension (CSF) of a free surface, sigma per type.

The proof of issue 5: a 2D square drop (no gravity, laminar viscosity, pair sphcast with fix
sphcast/integrate) relaxes to a circle whose inner pressure is the Laplace pressure sigma/R
within 10 %. Besides: the curvature of a disc and of a flat surface at rest, sigma = 0 and
types without sigma get no force, every error message, and 1 vs 2 MPI ranks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import INPUTS, expect_error, lmp, read_dump_sorted, run_lmp_cli
from sphcast.surface_check import drop, shape

DROP = INPUTS / "surface" / "in.drop"

# CI size: ndx 20 (R/dx = 11.3), to 4 ms (about 10 capillary times t_c = sqrt(rho R^3/sigma))
NDX = 20


@pytest.fixture(scope="module")
def relaxed():
    return drop(NDX, sigma=1.0, tend=4.0e-3, snapshots=(0.0,))


def test_square_drop_becomes_round(relaxed, record_property):
    """Shape: the outermost particle's distance from the centre in 16 angular sectors,
    largest / smallest: 1.41 for the initial square, below 1.08 once relaxed (a circle of
    lattice particles at R/dx = 11 gives 1.03-1.06); the 4-fold (cos 4 theta) amplitude of
    those radii falls from 0.11 below 0.03."""
    t0, x0, y0, _ = relaxed["snaps"][0]
    s0 = shape(x0, y0)
    record_property("ratio", relaxed["ratio"])
    record_property("m4", relaxed["m4"])
    print(f"\nsquare drop ndx {NDX}: ratio {s0['ratio']:.3f} -> {relaxed['ratio']:.3f}, "
          f"m4 {s0['m4']:.3f} -> {relaxed['m4']:.4f}, {relaxed['steps']} steps, "
          f"{relaxed['wall_s']:.1f} s")
    assert s0["ratio"] > 1.35 and s0["m4"] > 0.08
    assert relaxed["ratio"] < 1.08
    assert relaxed["m4"] < 0.03


def test_square_drop_laplace_pressure(relaxed, record_property):
    """The mean pressure within R/2 of the centre, averaged over the last quarter of the run,
    minus the background (0: pb = 0, nothing outside) is sigma/R within 10 %, R = L/sqrt(pi)
    from the drop's area."""
    err = relaxed["p_err"]
    record_property("p_err", err)
    print(f"\nLaplace: inner {relaxed['p_inner']:.2f} Pa, sigma/R {relaxed['laplace']:.2f} Pa, "
          f"error {100 * err:+.2f} %")
    assert abs(err) < 0.10


def _static(setup: list[str], sigma: str = "1.0"):
    """Forces and the fix's per-atom output after run 0 of a drop at rest."""
    l = lmp()
    for c in setup:
        l.command(c)
    l.command(f"fix st all sphcast/surface sigma * {sigma}")
    l.command("run 0")
    n = l.get_natoms()
    x = np.array(l.gather_atoms("x", 1, 3)).reshape(n, 3)
    f = np.array(l.gather_atoms("f", 1, 3)).reshape(n, 3)
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
    nloc = l.extract_global("nlocal")
    o = np.array(l.numpy.extract_fix("st", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:nloc])
    ids = np.array(l.numpy.extract_atom("id")[:nloc])
    o = o[np.argsort(ids)]
    l.close()
    return x, f, o


def _box(region: str, boundary: str = "f f p", dx: float = 5.0e-5, hfac: float = 1.5):
    h = hfac * dx
    return [
        "units si", "dimension 2", "atom_style sph", "atom_modify map array",
        f"boundary {boundary}",
        f"region box block -1e-3 1e-3 -1e-3 1e-3 {-0.5 * dx} {0.5 * dx} units box",
        "create_box 1 box", f"lattice sq {dx} origin 0.5 0.5 0.0", region,
        "create_atoms 1 region drop", f"mass 1 {1000 * dx * dx}", "reset_atoms id sort yes",
        "set group all sph/rho 1000", "pair_style sphcast kernel wendland",
        f"pair_coeff 1 1 1000 15 0.5 {h}", f"neighbor {0.3 * dx} bin",
    ]


def test_disc_curvature_is_one_over_r():
    """A lattice disc of radius R = 12 dx at rest: the curvature the fix uses (f_ID[1]) on
    the outermost particles is 1/R within 10 % on average (the outer particles sit half a
    spacing inside R: 1/(R - dx/2) is 4 % above), and the force on each points to the
    centre."""
    dx, R = 5.0e-5, 12 * 5.0e-5
    x, f, o = _static(_box(f"region drop cylinder z 0 0 {R} INF INF units box"))
    r = np.hypot(x[:, 0], x[:, 1])
    outer = r > R - dx
    k = o[outer, 0]
    print(f"\ndisc R/dx 12: kappa R on the outer row {np.mean(k) * R:.3f} "
          f"(min {k.min() * R:.3f}, max {k.max() * R:.3f})")
    assert abs(np.mean(k) * R - 1.0) < 0.10
    fr = (f[outer, 0] * x[outer, 0] + f[outer, 1] * x[outer, 1]) / r[outer]
    assert (fr < 0).all()


def test_flat_surface_feels_no_force():
    """A slab periodic in x with flat free surfaces at y = +-0.5 mm: zero curvature and zero
    force (to round-off), however truncated the support."""
    x, f, o = _static(_box("region drop block INF INF -0.5e-3 0.5e-3 INF INF units box",
                           boundary="p f p"))
    fs = np.abs(f[:, :2]).max()
    print(f"\nflat: max |kappa| {np.abs(o[:, 0]).max():.3e} 1/m, max |f| {fs:.3e} N")
    assert np.abs(o[:, 0]).max() * 1e-3 < 1e-9
    assert fs < 1e-12


def test_sigma_zero_gives_no_force_and_force_scales_with_sigma():
    """sigma 0 adds nothing (forces bit-identical to no fix); the force is linear in sigma."""
    setup = _box("region drop block -0.25e-3 0.25e-3 -0.25e-3 0.25e-3 INF INF units box")
    l = lmp()
    for c in setup:
        l.command(c)
    l.command("run 0")
    n = l.get_natoms()
    f_none = np.array(l.gather_atoms("f", 1, 3)).reshape(n, 3)
    l.close()
    _, f0, _ = _static(setup, "0.0")
    _, f1, _ = _static(setup, "1.0")
    _, f2, _ = _static(setup, "2.0")
    assert np.array_equal(f0, f_none)
    assert np.abs(f1).max() > 0
    np.testing.assert_allclose(f2 - f_none, 2.0 * (f1 - f_none), rtol=1e-12, atol=1e-20)


def test_types_without_sigma_get_no_force():
    """sigma is per type: type 2 (not named) colours the surface but gets no force."""
    setup = _box("region drop block -0.25e-3 0.25e-3 -0.25e-3 0.25e-3 INF INF units box")
    setup = [c.replace("create_box 1 box", "create_box 2 box") for c in setup]
    setup += ["mass 2 2.5e-6", "set type 1 type/fraction 2 0.5 4821"]
    setup = [c.replace("pair_coeff 1 1", "pair_coeff * *") for c in setup]
    l = lmp()
    for c in setup:
        l.command(c)
    l.command("fix st all sphcast/surface sigma 1 1.0")
    l.command("run 0")
    n = l.get_natoms()
    f = np.array(l.gather_atoms("f", 1, 3)).reshape(n, 3)
    t = np.array(l.gather_atoms("type", 0, 1))
    l.close()
    assert (t == 2).sum() > 10 and (t == 1).sum() > 10
    assert np.abs(f[t == 2]).max() == 0.0
    assert np.abs(f[t == 1]).max() > 0.0


# --------------------------------------------------------------------------- errors

BOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 2 box",
    "lattice sq 0.001 origin 0.5 0.5 0", "create_atoms 1 box", "mass * 1.0e-3",
    "set group all sph/rho 1000.0",
]
PAIR = BOX + ["pair_style sphcast kernel wendland", "pair_coeff * * 1000 10 1e-3 0.0012"]

ERROR_CASES = [
    ("fix st all sphcast/surface", ["fix sphcast/surface", "missing"]),
    ("fix st all sphcast/surface sigma 1", ["fix sphcast/surface", "missing"]),
    ("fix st all sphcast/surface sigma 1 0.07 sigma 2",
     ["Fix sphcast/surface", "sigma needs a type"]),
    ("fix st all sphcast/surface tension 1 0.07", ["Fix sphcast/surface", "unknown keyword",
                                                   "tension"]),
    ("fix st all sphcast/surface sigma 1 -0.07", ["Fix sphcast/surface", "sigma", "-0.07",
                                                  ">= 0"]),
    ("fix st all sphcast/surface sigma 1 high", ["Fix sphcast/surface", "sigma", "high",
                                                 "not a number"]),
    ("fix st all sphcast/surface sigma 1 1e400", ["Fix sphcast/surface", "1e400", "range"]),
    ("fix st all sphcast/surface sigma 3 0.07", ["Fix sphcast/surface", "type 3"]),
    ("fix st all sphcast/surface sigma water 0.07", ["Fix sphcast/surface", "type water"]),
]


@pytest.mark.parametrize("cmd,words", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_errors(cmd, words):
    expect_error(PAIR + [cmd], words)


def test_needs_pair_sphcast():
    expect_error(BOX + ["pair_style zero 0.002", "pair_coeff * *",
                        "fix st all sphcast/surface sigma * 0.07", "run 0"],
                 ["Fix sphcast/surface", "pair_style sphcast"])


def test_needs_atom_style_sph():
    expect_error(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                  "create_box 1 box", "fix st all sphcast/surface sigma 1 0.07"],
                 ["Fix sphcast/surface", "atom_style sph"])


# --------------------------------------------------------------------------- MPI

def test_two_ranks_match_one(tmp_path):
    """The square drop on 1 and on 2 ranks (2 x 1 and 1 x 2 grids): forces (all surface
    tension at step 0: the drop is at rest at P = 0) and the fix's curvature identical to
    1e-12 at step 0, positions within 1e-9 of L after 20 steps."""
    def run(nprocs, procs):
        cwd = tmp_path / f"r{nprocs}_{procs.replace(' ', '')}"
        cwd.mkdir()
        run_lmp_cli(DROP, dict(ndx=16, steps=20, procs=procs, dump="traj", dumpevery=20),
                    nprocs=nprocs, cwd=cwd, timeout=120)
        text = (cwd / "traj").read_text()
        frames = text.split("ITEM: TIMESTEP")[1:]
        out = []
        for fr in frames:
            p = cwd / "one"
            p.write_text("ITEM: TIMESTEP" + fr)
            out.append(read_dump_sorted(p))
        return out

    a = run(1, "* * *")
    fa = np.column_stack([a[0]["fx"], a[0]["fy"]])
    assert np.abs(fa).max() > 0
    for procs in ("2 1 1", "1 2 1"):
        b = run(2, procs)
        fb = np.column_stack([b[0]["fx"], b[0]["fy"]])
        assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max(), procs
        ka, kb = a[0]["f_st[1]"], b[0]["f_st[1]"]
        assert np.abs(ka - kb).max() <= 1e-12 * np.abs(ka).max(), procs
        xa = np.column_stack([a[-1]["x"], a[-1]["y"]])
        xb = np.column_stack([b[-1]["x"], b[-1]["y"]])
        assert np.abs(xa - xb).max() <= 1e-9 * 1e-3, procs
