"""fix sphcast/surface: surface tension (CSF) of a free surface, sigma per type.

The proof: a 2D square drop (no gravity, laminar viscosity, pair sphcast with fix
sphcast/integrate) relaxes to a circle whose inner pressure is the Laplace pressure sigma/R
within 10 %. Besides: the curvature of a disc and of a flat surface at rest, sigma = 0 and
types without sigma get no force, every error message, and 1 vs 2 MPI ranks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import INPUTS, expect_error, lmp, read_dump_sorted, run_lmp_cli
from sphcast.verify.surface_check import drop, shape

DROP = INPUTS / "surface" / "in.drop"

# CI size: ndx 20 (R/dx = 11.3), to 4 ms (about 10 capillary times t_c = sqrt(rho R^3/sigma))
NDX = 20


KERNELS = {"wendland-1.5": dict(kernel="wendland", hfac=1.5),
           "cubic-1.3": dict(kernel="cubic", hfac=1.3)}


@pytest.fixture(scope="module", params=list(KERNELS))
def relaxed(request):
    return drop(NDX, sigma=1.0, tend=4.0e-3, snapshots=(0.0,), **KERNELS[request.param])


def test_square_drop_becomes_round(relaxed, record_property):
    """Shape: the outermost particle's distance from the centre in 16 angular sectors,
    largest / smallest: 1.33 for the initial square (20 x 20 particles), below 1.08 once
    relaxed (measured 1.047 Wendland C2 h = 1.5 dx, 1.040 cubic h = 1.3 dx); the 4-fold (cos 4 theta) amplitude of those radii falls from
    0.18 below 0.04 (measured 0.018, 0.013)."""
    t0, x0, y0, _ = relaxed["snaps"][0]
    s0 = shape(x0, y0)
    record_property("ratio", relaxed["ratio"])
    record_property("m4", relaxed["m4"])
    print(f"\nsquare drop ndx {NDX}: ratio {s0['ratio']:.3f} -> {relaxed['ratio']:.3f}, "
          f"m4 {s0['m4']:.3f} -> {relaxed['m4']:.4f}, {relaxed['steps']} steps, "
          f"{relaxed['wall_s']:.1f} s")
    assert s0["ratio"] > 1.3 and s0["m4"] > 0.08
    assert relaxed["ratio"] < 1.08
    assert relaxed["m4"] < 0.04


def test_without_the_fix_the_square_stays():
    """The same deck without fix sphcast/surface: no force at all, the square stays."""
    r = drop(NDX, tension="no", tend=0.5e-3, average=0.5)
    assert r["ratio"] > 1.3
    assert abs(r["p_inner"]) < 1e-9


def test_square_drop_laplace_pressure(relaxed, record_property):
    """The mean pressure within R/2 of the centre, averaged over the last quarter of the run,
    minus the background (0: pb = 0, nothing outside) is sigma/R within 10 %, R = L/sqrt(pi)
    from the drop's area (measured -2.1 % Wendland C2 h = 1.5 dx, -2.7 % cubic h = 1.3 dx)."""
    err = relaxed["p_err"]
    record_property("p_err", err)
    print(f"\nLaplace: inner {relaxed['p_inner']:.2f} Pa, sigma/R {relaxed['laplace']:.2f} Pa, "
          f"error {100 * err:+.2f} %")
    assert abs(err) < 0.10


def _static(setup: list[str], sigma: str = "1.0", atoms=None):
    """Forces and the fix's per-atom output (sorted by ID) after run 0 of a drop at rest;
    ``atoms``: positions (n x 3) to create before the rest of ``setup``'s second part."""
    l = lmp()
    for c in setup:
        if c == "CREATE":
            n = len(atoms)
            l.create_atoms(n, list(range(1, n + 1)), [1] * n, list(np.ravel(atoms)))
            continue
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


def _box(region: str | None, boundary: str = "f f p", dx: float = 5.0e-5, hfac: float = 1.5,
         ntypes: int = 1):
    """A 2D box of side 2 mm with the atoms of ``region`` on the dx lattice (None: the
    atoms given to _static), pair sphcast wendland h = hfac dx, at rest with P = 0."""
    h = hfac * dx
    create = (["CREATE"] if region is None else
              [f"lattice sq {dx} origin 0.5 0.5 0.0", region, "create_atoms 1 region drop"])
    return [
        "units si", "dimension 2", "atom_style sph", "atom_modify map array",
        f"boundary {boundary}",
        f"region box block -1e-3 1e-3 -1e-3 1e-3 {-0.5 * dx} {0.5 * dx} units box",
        f"create_box {ntypes} box", *create, f"mass * {1000 * dx * dx}",
        "reset_atoms id sort yes", "set group all sph/rho 1000",
        "pair_style sphcast kernel wendland diffusion none", f"pair_coeff * * 1000 15 0.5 {h}",
        f"neighbor {0.3 * dx} bin",
    ]


def _ring_disc(R: float, dx: float) -> np.ndarray:
    """A disc of radius R as rings of particles at R - (k + 1/2) dx, each with its
    perimeter / dx particles evenly spaced (a smooth surface, unlike a lattice disc's
    staircase), and one particle at the centre."""
    pts = [(0.0, 0.0, 0.0)]
    k = 0
    while R - (k + 0.5) * dx > 0.75 * dx:
        r = R - (k + 0.5) * dx
        m = int(round(2 * math.pi * r / dx))
        a = 2 * math.pi * (np.arange(m) + 0.5 * (k % 2)) / m
        pts += [(r * math.cos(t), r * math.sin(t), 0.0) for t in a]
        k += 1
    return np.array(pts)


@pytest.mark.parametrize("ndx", [8, 12, 20])
def test_disc_curvature_is_one_over_r(ndx):
    """A disc of radius R = ndx dx (rings of particles, at rest): the curvature the fix uses
    (f_ID[1]) on the outer ring (at R - dx/2) is 1/R within 3 % on average, 5 % on each
    particle (measured: 0.8 %, 0.4 %, 0.1 % on average at R/dx = 8, 12, 20), and the force
    on each points to the centre."""
    dx = 5.0e-5
    R = ndx * dx
    x, f, o = _static(_box(None), atoms=_ring_disc(R, dx))
    r = np.hypot(x[:, 0], x[:, 1])
    outer = r > R - dx
    k = o[outer, 0] * R
    print(f"\ndisc R/dx {ndx}: kappa R on the outer ring {np.mean(k):.4f} "
          f"(min {k.min():.4f}, max {k.max():.4f})")
    assert abs(np.mean(k) - 1.0) < 0.03
    assert np.abs(k - 1.0).max() < 0.05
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


def test_sphere_3d_force_balance():
    """3D: a lattice sphere (sc, R = 8 dx) at rest. The total inward force of the fix over
    the sphere's surface 4 pi R^2 (R from its volume) is the Laplace pressure 2 sigma/R
    within 10 % (measured -3.6 %), and it points inward on nearly every surface particle."""
    dx = 5.0e-5
    setup = [c.replace("dimension 2", "dimension 3").replace("boundary f f p", "boundary f f f")
             for c in _box(f"region drop sphere 0 0 0 {8 * dx} units box", dx=dx)]
    setup = [c.replace(f"{-0.5 * dx} {0.5 * dx} units box", "-1e-3 1e-3 units box")
             .replace("lattice sq", "lattice sc").replace("origin 0.5 0.5 0.0", "origin 0.5 0.5 0.5")
             .replace(f"mass * {1000 * dx * dx}", f"mass * {1000 * dx**3}") for c in setup]
    x, f, o = _static(setup)
    n = len(x)
    R = (3 * n * dx**3 / (4 * math.pi)) ** (1 / 3)
    r = np.linalg.norm(x, axis=1)
    fr = -(f * x).sum(1) / np.maximum(r, 1e-30)
    p = fr.sum() / (4 * math.pi * R**2)
    print(f"\nsphere R/dx {R / dx:.2f}: force / (4 pi R^2) = {p * R / 2:.4f} x 2 sigma/R")
    assert abs(p * R / 2 - 1.0) < 0.10
    assert (fr[o[:, 1] > 0] > 0).mean() > 0.85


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
    setup = _box("region drop block -0.25e-3 0.25e-3 -0.25e-3 0.25e-3 INF INF units box",
                 ntypes=2)
    setup += ["set type 1 type/fraction 2 0.5 4821"]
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


def test_sigma_per_type_and_later_sigma_overrides():
    """'sigma * 1.0 sigma 2 2.0': type 1 feels the force of sigma 1, type 2 twice the force
    it feels under 'sigma * 1.0' (the later sigma overrides the range for type 2)."""
    setup = _box("region drop block -0.25e-3 0.25e-3 -0.25e-3 0.25e-3 INF INF units box",
                 ntypes=2)
    setup += ["set type 1 type/fraction 2 0.5 4821"]
    _, f1, _ = _static(setup, "1.0")
    _, f12, _ = _static(setup, "1.0 sigma 2 2.0")
    l = lmp()
    for c in setup:
        l.command(c)
    t = np.array(l.gather_atoms("type", 0, 1))
    l.close()
    assert np.array_equal(f12[t == 1], f1[t == 1])
    np.testing.assert_allclose(f12[t == 2], 2.0 * f1[t == 2], rtol=1e-14, atol=0)
    assert np.abs(f1[t == 2]).max() > 0


# --------------------------------------------------------------------------- errors

BOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 2 box",
    "lattice sq 0.001 origin 0.5 0.5 0", "create_atoms 1 box", "mass * 1.0e-3",
    "set group all sph/rho 1000.0",
]
PAIR = BOX + ["pair_style sphcast kernel wendland diffusion none", "pair_coeff * * 1000 10 1e-3 0.0012"]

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
        p = run_lmp_cli(DROP, dict(ndx=16, steps=20, procs=procs, dump="traj", dumpevery=20),
                        nprocs=nprocs, cwd=cwd, timeout=120)
        # every rank owns particles: the comparison is of a real decomposition
        nloc = next(s for s in p.stdout.splitlines() if s.startswith("Nlocal:")).split()
        assert float(nloc[nloc.index("min") - 1]) > 0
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
