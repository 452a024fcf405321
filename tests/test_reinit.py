"""fix sphcast/integrate reinit: the interior density relaxed towards the kernel sum.

The continuity form keeps rho - sum_j m_j W_ij fixed along each path, so a block made at
rho0 but 10 % wider than the lattice spacing (a "foam", what inlet layers and stretched
streams leave behind in the plate) stays 10 % too wide for ever. With reinit it contracts to
the lattice spacing. Checked: the formula itself on a disordered periodic block (every
particle interior), the centroid test that leaves free-surface particles alone, the foam's
contraction, 1 vs 2 ranks, and each error message."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import DECKS, expect_error, gather, lmp, run_lmp_cli, read_dump_sorted

DECK = DECKS / "in.random_block"
DX, N = 1.0e-3, 12
H = 1.3 * DX
RHO0 = 1000.0


def wendland2d(r, h):
    q = r / h
    return 7.0 / (4.0 * np.pi * h * h) * np.where(q < 2.0, (1.0 - 0.5 * q) ** 4 * (2.0 * q + 1.0),
                                                  0.0)


def block_pairs(x, box):
    """The pairs within 2h on the periodic 2D block (minimum image): the pairs (i < j), their
    separations x_j - x_i and their kernel values W_ij."""
    t = cKDTree(np.mod(x[:, :2], box), boxsize=box)
    pairs = t.query_pairs(2.0 * H, output_type="ndarray")
    d = x[pairs[:, 1], :2] - x[pairs[:, 0], :2]
    d -= box * np.round(d / box)
    return pairs, d, wendland2d(np.linalg.norm(d, axis=1), H)


def kernel_sums(x, box):
    """S_i = m W(0) + sum_j m W_ij and the centroid c_i = |sum_j W_ij x_ij| / (h sum_j W_ij)
    on the periodic 2D block (minimum image)."""
    m = RHO0 * DX * DX
    pairs, d, w = block_pairs(x, box)
    n = len(x)
    S = np.full(n, m * wendland2d(0.0, H))
    ws = np.zeros(n)
    mom = np.zeros((n, 2))
    for a, b, sgn in ((0, 1, 1.0), (1, 0, -1.0)):
        np.add.at(S, pairs[:, a], m * w)
        np.add.at(ws, pairs[:, a], w)
        np.add.at(mom, pairs[:, a], sgn * w[:, None] * d)
    return S, np.linalg.norm(mom, axis=1) / (H * ws)


def one_step(extra: str = "", steps: int = 1):
    l = lmp(dict(dim=2, n=N))
    l.file(str(DECK))
    l.command("unfix int")
    l.command(f"fix int all sphcast/integrate {extra}")
    l.command(f"run {steps}")
    x, rho = gather(l, "x", 3), gather(l, "rho", 1)
    l.close()
    return x, rho


def lattice_sum_2d(a, h):
    """a^2 sum_n W(|n| a) over the square lattice (reinit/lattice's reference)."""
    k = int(np.ceil(2 * h / a))
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    return a * a * wendland2d(a * np.hypot(i, j), h).sum()


def cubic3d(r, h):
    q = r / h
    return 1.0 / (np.pi * h ** 3) * np.where(q < 1.0, 1.0 - 1.5 * q * q + 0.75 * q ** 3,
                                             np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))


def test_a_lattice_at_rest_stays_at_rho0():
    """A periodic simple cubic lattice at rest at rho0 (3D, cubic spline, h = 1.2 dx: the
    inlet's and sphcast mould's lattice) has the kernel sum S = 1.00081 rho0. With
    reinit/lattice yes (default) reinit leaves it at rho0 (to 1e-12); with no, reinit
    compresses it to S (in the 3 m/s jet at c0 = 78 m/s that is 11 kPa in the slot, which
    blows the jet up to 4 m/s)."""
    a, h = 1.0e-3, 1.2e-3
    k = 3
    i, j, l = np.meshgrid(*(np.arange(-k, k + 1),) * 3)
    S = a ** 3 * cubic3d(a * np.sqrt(i * i + j * j + l * l), h).sum()
    assert 1.0007 < S < 1.0009
    for lat, want in (("yes", 1.0), ("no", S), ("yes reinit/target shepard", 1.0)):
        l_ = lmp()
        for c in ["units si", "dimension 3", "atom_style sph", "boundary p p p",
                  "region box block 0 0.008 0 0.008 0 0.008", "create_box 1 box",
                  "lattice sc 0.001 origin 0.5 0.5 0.5", "create_atoms 1 box",
                  "mass 1 $(1000.0*0.001^3)", "set group all sph/rho 1000.0",
                  "pair_style sphcast kernel cubic diffusion none", "pair_coeff 1 1 1000.0 10.0 0.0 0.0012",
                  "neighbor 0.0003 bin",
                  f"fix int all sphcast/integrate reinit 1.0 reinit/lattice {lat}",
                  "timestep 1e-6", "run 3"]:
            l_.command(c)
        rho = gather(l_, "rho", 1)
        l_.close()
        assert np.abs(rho / 1000.0 - want).max() < 1e-12, (lat, rho.min(), rho.max())


def expected(rho, S, theta, floor=1.0, lattice=True):
    if lattice:
        S = S / lattice_sum_2d(DX, H)
    target = np.maximum(S, floor * RHO0)
    move = (target < rho) | (S > rho)
    return np.where(move, rho + theta * (target - rho), rho)


def test_reinit_is_the_documented_relaxation():
    """rho_i <- rho_i + THETA (max(S_i / L, F rho0) - rho_i), S_i the kernel sum and L the
    square lattice's a^2 sum_n W(|n| a) (reinit/lattice yes, the default; L = 1 with no),
    to 1e-12."""
    x0, rho0 = one_step()
    assert abs(lattice_sum_2d(DX, H) - 1.0) > 1e-4     # the normalisation is visible here
    for floor, lat in ((1.0, "yes"), (0.95, "yes"), (1.0, "no")):
        x1, rho1 = one_step(f"reinit 0.5 reinit/centroid 0.99 reinit/floor {floor} "
                            f"reinit/lattice {lat}")
        assert np.abs(x1 - x0).max() == 0.0    # applied after the step: positions untouched
        S, c = kernel_sums(x1, N * DX)
        assert c.max() < 0.99
        assert np.abs(S / RHO0 - 1.0).max() > 0.02    # the disordered block: S far from rho
        want = expected(rho0, S, 0.5, floor, lattice=lat == "yes")
        assert np.abs(rho1 - want).max() <= 1e-12 * RHO0
        assert np.abs(rho1 - rho0).max() > 1e-3 * RHO0


def shepard_means(x, rho_self, rho, box, with_volume=False):
    """(m W(0) + sum_j m W_ij) / (m W(0) / rho_self_i + sum_j (m / rho_j) W_ij) on the
    periodic 2D block: the Shepard mean of the densities around each particle, itself
    included (and, with_volume, its denominator, the kernel's filled volume Gamma_i)."""
    m = RHO0 * DX * DX
    pairs, _, w = block_pairs(x, box)
    w0 = wendland2d(0.0, H)
    num = np.full(len(x), m * w0)
    den = m * w0 / rho_self
    for a, b in ((0, 1), (1, 0)):
        np.add.at(num, pairs[:, a], m * w)
        np.add.at(den, pairs[:, a], m / rho[pairs[:, b]] * w)
    return (num / den, den) if with_volume else num / den


def test_complete_target_is_the_documented_blend():
    """reinit/target complete: G_i = min(1, Gamma_i / L) (Gamma_i the Shepard denominator, L
    the square lattice's), target = max(G <rho>_i + (1 - G) rho0, F rho0), rate
    max(THETA, 1 - G), every particle, to 1e-12 on the disordered periodic block."""
    l = lmp(dict(dim=2, n=N))
    l.file(str(DECK))
    rho_n, drho_n = gather(l, "rho", 1), gather(l, "drho", 1)
    dt = l.extract_global("dt")
    l.close()
    rho_star = rho_n + dt * drho_n
    x0, rho_plain = one_step()
    L = lattice_sum_2d(DX, H)
    for floor, theta in ((0.5, 0.5), (1.0, 0.3)):
        x1, rho1 = one_step(f"reinit {theta} reinit/floor {floor} reinit/target complete")
        assert np.abs(x1 - x0).max() == 0.0
        mean, vol = shepard_means(x1, rho_plain, rho_star, N * DX, with_volume=True)
        G = np.minimum(1.0, vol / L)
        assert G.min() < 0.999 and (G == 1.0).any()    # both branches of the clip are used
        target = np.maximum(G * mean + (1.0 - G) * RHO0, floor * RHO0)
        th = np.maximum(theta, 1.0 - G)
        want = rho_plain + th * (target - rho_plain)
        assert np.abs(rho1 - want).max() <= 1e-12 * RHO0, (floor, theta)


LONE = """units si
dimension 2
atom_style sph
boundary p p p
region box block 0 0.02 0 0.02 -0.0005 0.0005
create_box 1 box
create_atoms 1 single 0.01 0.01 0 units box
mass 1 $(1000.0*0.001^2)
set group all sph/rho {rho}
pair_style sphcast kernel wendland diffusion none
pair_coeff 1 1 1000.0 10.0 0.0 0.0013
neighbor 0.0003 bin
fix int all sphcast/integrate reinit 0.1 reinit/surface yes reinit/target {target}
timestep 1e-6"""


@pytest.mark.parametrize("rho", [900.0, 1030.0])
def test_complete_target_takes_a_lone_drop_to_rho0_at_once(rho):
    """A particle with no neighbour (a drop: its kernel is all but empty, G = m W(0)/(rho L)
    = 0.28-0.36) is relaxed at the rate 1 - G, towards max(G rho + (1 - G) rho0, rho0): after
    one step exactly that; after 10 steps within 2e-4 of rho0. The Shepard target (its own
    density, floored at rho0) lifts a drop below rho0 at THETA = 0.1 only (0.9^10 of the way left:
    3.5 % for 900) and leaves one above it where it is (docs/stability.md: with the Shepard target
    the baffle fails on a density 4.2 % off, with the complete one it survives)."""
    out = {}
    for target in ("complete", "shepard"):
        l = lmp()
        for c in LONE.format(rho=rho, target=target).splitlines():
            l.command(c)
        l.command("run 1")
        r1 = gather(l, "rho", 1)[0]
        l.command("run 9")
        out[target] = r1, gather(l, "rho", 1)[0]
        l.close()
    m, h = 1000.0 * 1e-6, 1.3e-3
    G = m * wendland2d(0.0, h) / rho / lattice_sum_2d(1e-3, h)
    assert 0.25 < G < 0.4
    want1 = rho + (1.0 - G) * (max(G * rho + (1.0 - G) * RHO0, RHO0) - rho)    # F = 1
    assert abs(out["complete"][0] - want1) <= 1e-12 * RHO0
    assert abs(out["complete"][1] / RHO0 - 1.0) < 2e-4
    if rho < RHO0:
        assert abs(out["shepard"][1] / RHO0 - 1.0) > 0.03
    else:
        assert out["shepard"][1] == rho


def test_shepard_target_is_the_documented_mean():
    """reinit/target shepard: rho_i <- rho_i + THETA (max(<rho>_i, F rho0) - rho_i) with
    <rho>_i the Shepard mean of the neighbours' force-time densities rho* (rho* = rho + dt
    drho of the step's start: the densities the pair style packed) and the particle's own
    density after the step, at the step's positions, to 1e-12;
    on a lattice at rest at rho0 it is rho0 exactly, and it takes the block's 1 % density
    noise down (THETA = 1)."""
    l = lmp(dict(dim=2, n=N))
    l.file(str(DECK))
    rho_n, drho_n = gather(l, "rho", 1), gather(l, "drho", 1)
    dt = l.extract_global("dt")
    l.close()
    dtf = 0.5 * dt
    rho_star = (rho_n + dtf * drho_n) + dtf * drho_n
    x0, rho_plain = one_step()
    for floor, theta in ((0.5, 0.5), (1.0, 0.5), (0.5, 1.0)):
        x1, rho1 = one_step(f"reinit {theta} reinit/centroid 0.99 reinit/floor {floor} "
                            "reinit/target shepard")
        assert np.abs(x1 - x0).max() == 0.0
        mean = shepard_means(x1, rho_plain, rho_star, N * DX)
        target = np.maximum(mean, floor * RHO0)
        want = rho_plain + theta * (target - rho_plain)
        assert np.abs(rho1 - want).max() <= 1e-12 * RHO0, (floor, theta)
        if floor == 0.5 and theta == 1.0:
            # a smoothing: the spread of the 1 % noise shrinks, the mean stays
            assert np.std(rho1) < 0.5 * np.std(rho_plain)
            assert abs(rho1.mean() - rho_plain.mean()) < 1e-3 * RHO0


def test_centroid_threshold_leaves_lopsided_particles_alone():
    x0, rho0 = one_step()
    x1, rho1 = one_step("reinit 1 reinit/centroid 0.06")
    S, c = kernel_sums(x1, N * DX)
    clear = np.abs(c - 0.06) > 1e-6
    inner, outer = clear & (c < 0.06), clear & (c >= 0.06)
    assert inner.sum() > 20 and outer.sum() > 20
    assert np.array_equal(rho1[outer], rho0[outer])
    assert np.abs(rho1[inner] - expected(rho0, S, 1.0)[inner]).max() <= 1e-12 * RHO0


FOAM = """units si
dimension 2
atom_style sph
boundary f f p
atom_modify map array
processors ${{procs}}
region box block -0.02 0.04 -0.02 0.04 -0.0005 0.0005
create_box 1 box
lattice sq {a} origin 0.5 0.5 0.0
region blk block 0 {L} 0 {L} -0.0005 0.0005 units box
create_atoms 1 region blk
mass 1 {m}
reset_atoms id sort yes
set group all sph/rho 1000
pair_style sphcast kernel cubic viscosity laminar diffusion none
pair_coeff 1 1 1000 10 0.05 {h}
neighbor {skin} bin
neigh_modify every 1 delay 0 check yes
fix int all sphcast/integrate dt/cfl 0.25 ${{rein}}
fix 2d all enforce2d
timestep {dt}
compute prho all property/atom rho
run ${{steps}}
write_dump all custom ${{out}} id x y z c_prho modify sort id format float %.17g
"""


def foam_deck(tmp_path, n=16, a=1.1):
    deck = tmp_path / "in.foam"
    deck.write_text(FOAM.format(a=a * DX, L=n * a * DX, m=RHO0 * DX * DX, h=H, skin=0.3 * DX,
                                dt=0.1 * H / 10.0))
    return deck


def inner_spacing(d):
    x = np.column_stack([d["x"], d["y"]])
    r = np.linalg.norm(x - x.mean(0), axis=1)
    inner = r < np.median(r)
    dist, _ = cKDTree(x).query(x, k=5)
    return dist[inner, 1:].mean() / DX, d["c_prho"][inner].mean()


@pytest.mark.parametrize("rein, lo, hi", [("none", 1.09, 1.11),
                                          ("reinit 0.02", 1.09, 1.11),
                                          ("reinit 0.02 reinit/floor 0.99", 0.97, 1.02)])
def test_foam_block_contracts_to_the_lattice_spacing(tmp_path, rein, lo, hi):
    """A free 16 x 16 block at 1.1 dx and rho0: plain continuity keeps it at 1.1 dx (its
    kernel sum is 0.83 rho0 and nothing ties rho to it). So does reinit with its default
    floor rho0, which never puts the fluid under tension. With reinit/floor 0.99 (tension
    down to P = B (0.99^7 - 1)) it contracts to the lattice spacing, 0.97-1.02 dx between
    nearest neighbours, at rho0 within 1 %."""
    deck = foam_deck(tmp_path)
    out = tmp_path / "foam.dump"
    run_lmp_cli(deck, dict(procs="1 1 1", rein="dt/min 0" if rein == "none" else rein, steps=1500,
                           out=out), cwd=tmp_path)
    s, r = inner_spacing(read_dump_sorted(out))
    assert lo <= s <= hi, f"{rein}: inner nearest-neighbour spacing {s:.3f} dx"
    assert abs(r / RHO0 - 1.0) < 0.01


COLUMN = """units si
dimension 2
atom_style sph
boundary p f p
atom_modify map array
region box block 0 {W} 0 0.04 -0.0005 0.0005
create_box 1 box
lattice sq {a} origin 0.5 0.5 0.0
region blk block 0 {W} 0 {Hc} -0.0005 0.0005 units box
create_atoms 1 region blk
mass 1 {m}
reset_atoms id sort yes
set group all sph/rho 1000
pair_style sphcast kernel cubic viscosity laminar diffusion none
pair_coeff 1 1 1000 10 0.05 {h}
neighbor {skin} bin
neigh_modify every 1 delay 0 check yes
fix g all gravity 9.81 vector 0 -1 0
fix int all sphcast/integrate dt/cfl 0.25 ${{rein}}
fix floor all wall/reflect ylo EDGE
fix 2d all enforce2d
timestep {dt}
compute prho all property/atom rho
run ${{steps}}
write_dump all custom ${{out}} id x y z c_prho modify sort id format float %.17g
"""


@pytest.mark.parametrize("rein, lo, hi", [("none", 0.85, 0.95), ("reinit 0.02", 0.97, 1.04)])
def test_foam_column_settles_to_the_lattice_density(tmp_path, rein, lo, hi):
    """The casting case: a 12 x 16 foam column (1.1 dx, rho0) on a floor under gravity.
    Without reinit it stands on its foam: it settles from 0.83 to 0.925 particles per
    lattice site (measured) and stops there, the excess density holding it up. With reinit
    0.02 (default floor rho0: no tension) its interior loses the excess and the column
    settles to one particle per site (1.016 measured; 0.97-1.04 asked)."""
    a, nx, ny = 1.1, 12, 16
    deck = tmp_path / "in.column"
    deck.write_text(COLUMN.format(W=nx * a * DX, Hc=ny * a * DX, a=a * DX, m=RHO0 * DX * DX,
                                  h=H, skin=0.3 * DX, dt=0.1 * H / 10.0))
    out = tmp_path / "column.dump"
    run_lmp_cli(deck, dict(rein="dt/min 0" if rein == "none" else rein, steps=3000, out=out),
                cwd=tmp_path)
    d = read_dump_sorted(out)
    # uniform column of height Hc: mean y = Hc / 2 (the floor at y = 0)
    height = 2.0 * d["y"].mean()
    packing = len(d["y"]) * DX * DX / (nx * a * DX * height)
    assert lo <= packing <= hi, f"{rein}: {packing:.3f} particles per lattice site"


def test_two_ranks_match_one(tmp_path):
    deck = foam_deck(tmp_path)
    res = []
    for np_ in (1, 2):
        out = tmp_path / f"foam{np_}.dump"
        run_lmp_cli(deck, dict(procs=f"{np_} 1 1", rein="reinit 0.05 reinit/floor 0.99", steps=200, out=out),
                    nprocs=np_, cwd=tmp_path)
        res.append(read_dump_sorted(out))
    a, b = res
    assert np.abs(a["x"] - b["x"]).max() <= 1e-9 * 16 * DX
    assert np.abs(a["c_prho"] - b["c_prho"]).max() <= 1e-9 * RHO0


def test_reinit_every_n_steps_at_the_rate_of_n_steps():
    """reinit/every N relaxes only on steps that are multiples of N, at 1 - (1 - THETA)^N."""
    x0, rho0 = one_step(steps=2)
    # step 1 of 2 with every 2: nothing; step 2: the relaxation at the two-step rate
    x1, rho1 = one_step("reinit 0.3 reinit/centroid 0.99 reinit/every 2", steps=2)
    assert np.abs(x1 - x0).max() == 0.0
    S, _ = kernel_sums(x1, N * DX)
    want = expected(rho0, S, 1.0 - 0.7**2)
    assert np.abs(rho1 - want).max() <= 1e-12 * RHO0
    assert np.abs(rho1 - rho0).max() > 1e-3 * RHO0
    # a one-step run with every 2 never relaxes; every 1 is the default
    _, r1 = one_step()
    _, r2 = one_step("reinit 0.3 reinit/every 2")
    assert np.array_equal(r1, r2)
    _, r3 = one_step("reinit 0.3 reinit/every 1")
    _, r4 = one_step("reinit 0.3")
    assert np.array_equal(r3, r4) and not np.array_equal(r3, r1)


@pytest.mark.parametrize("args, word", [
    ("reinit 0.1 reinit/every 0", "reinit/every 0"), ("reinit 0.1 reinit/every 2.5", "reinit/every 2.5"),
    ("reinit/every 10", "reinit/every needs reinit"),
    ("reinit 0", "reinit 0"), ("reinit 1.5", "reinit 1.5"), ("reinit abc", "abc"),
    ("reinit/centroid 0.1", "reinit/centroid needs reinit"),
    ("reinit/floor 0.99", "reinit/floor needs reinit"),
    ("reinit 0.1 reinit/floor 1.2", "reinit/floor 1.2"),
    ("reinit 0.1 reinit/centroid 1", "reinit/centroid 1"),
    ("reinit", "reinit needs a value"),
    ("reinit/surface yes", "reinit/surface needs reinit"),
    ("reinit 0.1 reinit/surface maybe", "reinit/surface maybe must be yes or no"),
    ("reinit/lattice no", "reinit/lattice needs reinit"),
    ("reinit 0.1 reinit/lattice 1", "reinit/lattice 1 must be yes or no"),
    ("reinit/target shepard", "reinit/target needs reinit"),
    ("reinit 0.1 reinit/target mean", "reinit/target mean must be kernel, shepard or complete"),
])
def test_reinit_errors(args, word):
    cmds = [f"include {DECK}", "unfix int", f"fix int all sphcast/integrate {args}"]
    expect_error(cmds, ["sphcast/integrate", word], dict(dim=2, n=6))


def _lone_drop(extra: str):
    """One fluid particle starting half a spacing above a wall of 3 layers (2D, no gravity)
    and moving straight up at 0.5 m/s: its continuity density loses the wall's kernel sum as
    it leaves (rho - S is constant along its path). Returns rho/rho0 at the start and at the
    end, and the lowest on the way."""
    dx, h, c0 = 1.0e-3, 1.2e-3, 10.0
    l = lmp()
    for c in [
        "units si", "dimension 2", "atom_style sph", "atom_modify map array",
        "boundary p f p",
        f"region box block 0 {20 * dx} {-3 * dx} {20 * dx} {-0.5 * dx} {0.5 * dx} units box",
        "create_box 2 box", f"lattice sq {dx} origin 0.5 0.5 0.0",
        "region wall block INF INF INF 0 INF INF units box",
        "create_atoms 2 region wall",
        f"create_atoms 1 single {10.5 * dx} {0.5 * dx} 0.0 units box",
        f"mass * {RHO0 * dx * dx}", "group fluid type 1", "group wall type 2",
        f"set group all sph/rho {RHO0}", "velocity fluid set 0.0 0.5 0.0 units box",
        "pair_style sphcast kernel cubic diffusion none", f"pair_coeff * * {RHO0} {c0} 1.0e-3 {h}",
        f"neighbor {0.3 * dx} bin", "neigh_modify every 1 delay 0 check yes",
        "fix nrm all property/atom d2_nrm 3", "set group wall d2_nrm[2] 1.0",
        "fix wallbc wall sphcast/wall fluid model adami normals nrm",
        f"fix int fluid sphcast/integrate {extra}",
        f"timestep {0.25 * h / c0}",
        "thermo 1000",
    ]:
        l.command(c)
    l.command("run 0")
    # the fluid particle was created last: the highest ID, the last row
    r0 = float(gather(l, "rho", 1)[-1])
    lowest = r0
    for _ in range(20):
        l.command("run 20")
        lowest = min(lowest, float(gather(l, "rho", 1)[-1]))
    y = float(gather(l, "x", 3)[-1, 1])
    r1 = float(gather(l, "rho", 1)[-1])
    l.close()
    return r0 / RHO0, r1 / RHO0, lowest / RHO0, y


def test_surface_floor_keeps_a_lone_drop_at_rho0():
    """reinit/surface yes: a particle leaving a wall (the tip of the metal front sliding off
    a runner wall, a drop splashed off the sprue foot) keeps its density near F rho0 instead
    of losing the wall's kernel sum (in the dx = 1 mm plate such a particle fell to 0.2 rho0
    and crashed the run on a negative density)."""
    _, r1_off, low_off, y = _lone_drop("reinit 0.02")
    assert y > 3.0e-3                         # it left the wall's kernel (support 2.4 mm)
    assert r1_off < 0.8                       # without: the wall's kernel sum is lost for good
    _, r1_on, low_on, _ = _lone_drop("reinit 0.02 reinit/surface yes")
    # with: it dips while it leaves the wall (in 160 steps; the relaxation's time constant
    # is 1/THETA = 50 steps), less deep, and comes back to F rho0 (F = 1 by default)
    assert low_on > low_off + 0.05 and r1_on > 0.99
    _, r1_f, _, _ = _lone_drop("reinit 0.02 reinit/floor 0.95 reinit/surface yes")
    assert 0.94 < r1_f < 0.97                 # up to F rho0 only, never above it
