"""compute sphcast/fill on a resting block in a box: the fill fraction is the particle volume
over the cavity volume, the free surface is the top layer, speeds and leaks are counted as
documented, wall particles record the first arrival; and every argument error."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import expect_error, lmp, read_dump_sorted, run_lmp_cli

DX = 0.001
RHO0 = 2371.0
H = 1.2 * DX
NX, NY, NZ = 8, 6, 6          # fluid block, lattice sites
L = 3                         # wall layers
V = 2.0 * NX * NY * NZ * DX**3   # the "cavity": twice the block (it is half full)

BASE = [
    "units si", "dimension 3", "atom_style sph", "atom_modify map array", "boundary f f f",
    f"lattice sc {DX} origin 0.5 0.5 0.5",
    f"region box block {-L} {NX + L} {-L} {NY + L} {-L} {2 * NZ} units lattice",
    "create_box 2 box", f"mass * {RHO0 * DX**3}",
    f"region fluid block 0 {NX} 0 {NY} 0 {NZ} units lattice",
    f"region inner block 0 {NX} 0 {NY} 0 INF units lattice",
    f"region cavity block 0 {NX * DX} 0 {NY * DX} 0 {2 * NZ * DX} units box",
    "region walls intersect 2 box inner side out",
    "create_atoms 1 region fluid", "create_atoms 2 region walls",
    "reset_atoms id sort yes",
    f"set group all sph/rho {RHO0}",
    "group metal type 1", "group wall type 2",
    "pair_style sphcast kernel cubic diffusion none",
    f"pair_coeff * * {RHO0} 10.0 1.6e-3 {H}",
    f"neighbor {0.3 * DX} bin", "neigh_modify exclude group wall wall",
    "timestep 1e-5",
]


def compute_vector(l, cid="fill", n=8):
    return np.array([l.extract_compute(cid, 0, 1)[k] for k in range(n)])


def peratom(l, cid="fill"):
    """Per-atom array of the compute for every atom, by ID, with x and type."""
    n = l.get_natoms()
    arr = l.numpy.extract_compute(cid, 1, 2)  # (nlocal, 3)
    ids = l.numpy.extract_atom("id")
    x = l.numpy.extract_atom("x")
    typ = l.numpy.extract_atom("type")
    nl = l.extract_setting("nlocal")
    o = np.argsort(ids[:nl])
    assert nl == n
    return np.array(arr[:nl])[o], np.array(x[:nl])[o], np.array(typ[:nl])[o]


@pytest.fixture(scope="module")
def block():
    l = lmp()
    for c in BASE + [f"compute fill metal sphcast/fill {V!r} region cavity wall wall",
                     "thermo_style custom step c_fill[1] c_fill[6]", "run 0"]:
        l.command(c)
    yield l
    l.close()


def test_fill_fraction_and_mass(block):
    v = compute_vector(block)
    n = NX * NY * NZ
    assert v[6] == n
    assert v[0] == pytest.approx(n * DX**3 / V, rel=1e-12)      # m/rho0 = dx^3: half full
    assert v[1] == pytest.approx(n * RHO0 * DX**3, rel=1e-12)
    assert v[4] == 0                                           # nothing outside


def test_free_surface_is_the_top_layer(block):
    a, x, typ = peratom(block)
    metal = typ == 1
    k = np.rint(x[:, 2] / DX - 0.5).astype(int)
    top = metal & (k == NZ - 1)
    deep = metal & (k <= NZ - 3)
    divr = a[:, 1]
    # inside, next to the walls included, div r is about 3; on the top layer about half
    assert np.all(divr[deep] > 2.7) and np.all(divr[deep] < 3.3)
    assert np.all(divr[top] < 2.55)
    assert np.all(a[top, 0] == 1.0) and np.all(a[deep, 0] == 0.0)
    assert np.all(a[~metal, 0] == 0.0)
    v = compute_vector(block)
    assert v[5] == a[metal, 0].sum() >= top.sum()


def test_arrival_near_walls_only(block):
    a, x, typ = peratom(block)
    wall = typ == 2
    # distance from each wall particle to the nearest metal particle
    from scipy.spatial import cKDTree

    d, _ = cKDTree(x[typ == 1]).query(x[wall])
    arr = a[wall, 2]
    assert np.all(arr[d < 1.5 * DX - 1e-12] == 0.0)            # reached at t = 0
    assert np.all(arr[d > 1.5 * DX + 1e-12] == -1.0)           # never reached
    assert np.all(a[typ == 1, 2] == -1.0)


def test_speeds_and_leaks():
    l = lmp()
    zt = (NZ - 0.5) * DX
    cmds = BASE + [
        # half of the top layer at 1 m/s, one deep particle at 5 m/s, one particle outside
        f"region topleft block 0 {NX // 2} 0 {NY} {NZ - 1} {NZ} units lattice",
        "group topleft region topleft",
        "velocity topleft set 1.0 0 0 units box",
        "region deep block 3 4 3 4 1 2 units lattice", "group deep region deep",
        "velocity deep set 5.0 0 0 units box",
        "region speed block INF INF INF INF INF INF units box",
        f"compute fill metal sphcast/fill {V!r} region cavity vcrit 0.5 speed/region speed",
        "run 0",
    ]
    for c in cmds:
        l.command(c)
    v = compute_vector(l)
    assert v[2] == pytest.approx(1.0, rel=1e-12)       # max free-surface speed
    assert v[7] == pytest.approx(5.0, rel=1e-12)       # max speed (a deep particle)
    nfast = (NX // 2) * NY
    assert v[3] == pytest.approx(nfast / v[5], rel=1e-12)
    # move one metal particle out of the cavity: counted, its mass and volume excluded
    l.command(f"set group deep x {-1.5 * DX}")
    l.command("run 0")
    w = compute_vector(l)
    n = NX * NY * NZ
    assert w[4] == 1
    assert w[1] == pytest.approx((n - 1) * RHO0 * DX**3, rel=1e-12)
    assert w[0] == pytest.approx((n - 1) * DX**3 / V, rel=1e-12)
    del zt
    l.close()


def test_arrival_time_later_and_restart(tmp_path):
    """A wall particle first reached during a run records that time; the times survive
    write_restart/read_restart with the compute defined again."""
    l = lmp()
    cmds = BASE + [
        # the block moves by prescribed motion at 1 m/s in +x: after 0.5 mm (50 steps) it is
        # within 1.5 dx of the +x wall's second layer
        f"compute fill metal sphcast/fill {V!r} region cavity wall wall",
        "fix mv metal move linear 1.0 0 0 units box", "thermo_style custom step time c_fill[1]",
        "thermo 10",
        "run 100",
    ]
    for c in cmds:
        l.command(c)
    a, x, typ = peratom(l)
    wall = typ == 2
    arr = a[wall, 2]
    t_end = 100 * 1e-5
    # moving 0.5 mm in x, the metal reaches wall sites it did not reach at t = 0
    later = (arr > 0.0)
    assert later.any()
    assert arr[later].min() == pytest.approx(60e-5, rel=1e-9)   # first thermo step past 50
    assert np.all(arr[later] <= t_end + 1e-15)
    # the times are the thermo steps' (every 10 steps)
    steps = np.rint(arr[later] / 1e-5)
    assert np.all(steps % 10 == 0)
    rs = tmp_path / "fill.restart"
    l.command(f"write_restart {rs}")
    l.close()
    l2 = lmp()
    for c in [f"read_restart {rs}", "pair_style sphcast kernel cubic diffusion none",
              f"pair_coeff * * {RHO0} 10.0 1.6e-3 {H}", "neigh_modify exclude group wall wall",
              f"compute fill metal sphcast/fill {V!r} wall wall", "run 0"]:
        l2.command(c)
    b, _, _ = peratom(l2)
    assert np.array_equal(b[wall, 2], arr)
    l2.close()


def test_two_ranks_match_one(tmp_path):
    """The compute sums over pair sphcast's half list with a reverse communication: div r,
    the free-surface flags and the arrival times of the moving block (it crosses the cut
    between the ranks and reaches walls owned by both) are those of one rank."""
    deck = tmp_path / "in.fill"
    deck.write_text("\n".join(["processors ${procs}"] + BASE + [
        f"compute fill metal sphcast/fill {V!r} region cavity wall wall",
        "fix mv metal move linear 1.0 0 0 units box", "thermo 10", "run 100",
        "write_dump all custom final.dump id type c_fill[1] c_fill[2] c_fill[3] modify sort id",
    ]) + "\n")
    out = {}
    for n, procs in ((1, "1 1 1"), (2, "2 1 1")):
        cwd = tmp_path / f"np{n}"
        cwd.mkdir()
        run_lmp_cli(deck, dict(procs=procs), nprocs=n, cwd=cwd, timeout=300)
        out[n] = read_dump_sorted(cwd / "final.dump")
    a, b = out[1], out[2]
    assert np.array_equal(a["id"], b["id"])
    np.testing.assert_allclose(b["c_fill[2]"], a["c_fill[2]"], rtol=0, atol=1e-12)
    assert np.array_equal(a["c_fill[1]"], b["c_fill[1]"])
    wall = a["type"] == 2
    assert (a["c_fill[3]"][wall] > 0).sum() > 10        # walls were reached during the run
    assert np.array_equal(a["c_fill[3]"], b["c_fill[3]"])


ERR = "compute sphcast/fill"


@pytest.mark.parametrize("args,words", [
    ("", ["Illegal", ERR]),
    ("abc", [ERR, "abc", "not a number"]),
    ("-1.0", [ERR, "-1.0", "positive"]),
    ("1e-6 colour red", [ERR, "unknown keyword", "colour"]),
    ("1e-6 region", [ERR, "region", "needs a value"]),
    ("1e-6 region nowhere", [ERR, "region", "nowhere", "does not exist"]),
    ("1e-6 speed/region nowhere", [ERR, "nowhere", "does not exist"]),
    ("1e-6 wall nogroup", [ERR, "wall group", "nogroup"]),
    ("1e-6 wall metal", [ERR, "metal", "is the metal group"]),
    ("1e-6 vcrit 0", [ERR, "vcrit", "positive"]),
    ("1e-6 surface -2", [ERR, "surface", "positive"]),
    ("1e-6 arrival 0.001", [ERR, "arrival", "needs keyword wall"]),
])
def test_errors(args, words):
    expect_error(BASE + [f"compute fill metal sphcast/fill {args}"], words)


def test_error_arrival_beyond_cutoff():
    expect_error(BASE + ["compute fill metal sphcast/fill 1e-6 wall wall arrival 0.01",
                         "run 0"], [ERR, "arrival distance", "cutoff"])


def test_error_without_pair_sphcast():
    base = [c for c in BASE if not c.startswith(("pair_", "neigh_modify"))]
    expect_error(base + ["pair_style zero 0.003", "pair_coeff * *",
                         "compute fill metal sphcast/fill 1e-6", "run 0"],
                 [ERR, "requires pair_style sphcast"])
