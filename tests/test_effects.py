"""Opt-in effects of pair_style sphcast: Monaghan artificial viscosity
(`viscosity artificial ALPHA`) and Fourtakas density diffusion (`diffusion fourtakas DELTA`).

Pair-level checks against the formulas of docs/pair_sphcast.md, conservation, newton on/off
and 1 vs 2 ranks; the hydrostatic tank (profile, pressure noise against molteni and none);
the inviscid dam break against Martin & Moyce; one test per argument error."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from conftest import INPUTS, expect_error, gather, lmp, read_dump_sorted, run_lmp_cli
from sphcast.verify.cases import dambreak, hydrostatic

HYDRO = INPUTS / "hydrostatic" / "in.hydrostatic"
DAMBREAK = INPUTS / "dambreak" / "in.dambreak"
S2 = 10.0 / (7.0 * math.pi)    # 2D cubic spline normalisation


def cubic_F_2d(r, h):
    """(1/r) dW/dr of the 2D cubic spline (docs/pair_sphcast.md)."""
    q = r / h
    if q < 1.0:
        return S2 / h**4 * (-3.0 + 2.25 * q)
    if q < 2.0:
        return -0.75 * S2 / h**3 * (2.0 - q) ** 2 / r
    return 0.0


# ------------------------------------------------------------------ artificial viscosity
H = 0.0012
PAIR2 = [  # two particles of two types (rho0 1000 and 1200, c0 10 and 30) at rho = rho0: P = 0
    "units si", "dimension 2", "atom_style sph", "boundary p p p", "atom_modify map array",
    "region box block -0.01 0.01 -0.01 0.01 -0.0005 0.0005 units box", "create_box 2 box",
    "create_atoms 1 single 0.0 0.0 0.0 units box",
    "create_atoms 2 single 0.0006 0.0008 0.0 units box",    # r = 0.001 = 0.833 h
    "mass 1 1.0e-3", "mass 2 1.5e-3",
    "set type 1 sph/rho 1000.0", "set type 2 sph/rho 1200.0",
]


def pair_forces(visc, v1, v2):
    l = lmp()
    for c in PAIR2 + [f"pair_style sphcast kernel cubic viscosity {visc} diffusion none",
                      f"pair_coeff 1 1 1000.0 10.0 1.0e-3 {H}",
                      f"pair_coeff 2 2 1200.0 30.0 1.0e-3 {H}",
                      "velocity all set 0 0 0", f"set atom 1 vx {v1[0]} vy {v1[1]}",
                      f"set atom 2 vx {v2[0]} vy {v2[1]}", "fix int all sphcast/integrate",
                      "run 0"]:
        l.command(c)
    f = gather(l, "f", 3)
    l.close()
    return f


def expected_av(alpha, v1, v2):
    """f_1 = - m1 m2 Pi_12 F x_12, Pi = -alpha cbar h mu_12 / rhobar for approaching pairs."""
    x12 = np.array([-0.0006, -0.0008, 0.0])
    v12 = np.array([v1[0] - v2[0], v1[1] - v2[1], 0.0])
    r2 = x12 @ x12
    vx = v12 @ x12
    if vx >= 0:
        return np.zeros(3)
    mu = H * vx / (r2 + 0.01 * H * H)
    Pi = -alpha * 0.5 * (10.0 + 30.0) * H * mu / (0.5 * (1000.0 + 1200.0))
    return -1.0e-3 * 1.5e-3 * Pi * cubic_F_2d(math.sqrt(r2), H) * x12


@pytest.mark.parametrize("alpha", [0.05, 1.0])
def test_artificial_viscosity_one_pair_matches_formula(alpha):
    """Approaching pair (two types: cbar and rhobar averaged): the force is Monaghan's
    -m_i m_j Pi_ij grad_i W_ij, along x_ij and repulsive, equal and opposite."""
    v1, v2 = (0.3, -0.1), (-0.2, -0.4)    # v_12 . x_12 < 0
    f = pair_forces(f"artificial {alpha}", v1, v2)
    ref = expected_av(alpha, v1, v2)
    assert np.abs(ref).max() > 0
    assert np.allclose(f[0], ref, rtol=1e-12, atol=0)
    assert np.allclose(f[1], -ref, rtol=1e-12, atol=0)
    assert f[0] @ np.array([-0.0006, -0.0008, 0.0]) > 0    # pushes 1 away from 2


def test_artificial_viscosity_is_zero_for_receding_pairs():
    f = pair_forces("artificial 1.0", (-0.3, 0.1), (0.2, 0.4))    # v_12 . x_12 > 0
    assert np.all(f == 0.0)


def test_artificial_viscosity_differs_from_laminar_and_none():
    v1, v2 = (0.3, -0.1), (-0.2, -0.4)
    av = pair_forces("artificial 0.1", v1, v2)
    lam = pair_forces("laminar", v1, v2)
    none = pair_forces("none", v1, v2)
    assert np.all(none == 0.0)    # P = 0: no pressure force
    assert np.abs(av - lam).max() > 0.1 * np.abs(lam).max()


def cluster(pair: str, boundary="f f p", newton="on", gravity=True, extra=()):
    """A 2D block of 12 x 12 particles, displaced, perturbed density and velocities:
    forces and drho of the setup force call after one step (so that diffusion fourtakas sees
    the g of fix gravity, see docs: the setup call uses the g of the last force call)."""
    dx = 0.001
    cmds = [
        "units si", "dimension 2", f"newton {newton}", "atom_style sph", f"boundary {boundary}",
        "atom_modify map array",
        f"region box block -0.002 {14 * dx} -0.002 {14 * dx} -0.0005 0.0005 units box",
        "create_box 1 box", f"lattice sq {dx} origin 0.5 0.5 0",
        f"region blk block 0 {12 * dx} 0 {12 * dx} INF INF units box",
        "create_atoms 1 region blk", f"mass 1 {1000.0 * dx * dx}", "reset_atoms id sort yes",
        f"variable ddx atom 0.2*{dx}*sin(7919.0*x+104729.0*y)",
        f"variable ddy atom 0.2*{dx}*sin(15485863.0*x+32452843.0*y+1.0)",
        "displace_atoms all move v_ddx v_ddy NULL units box",
        "variable r0 atom 1000.0*(1.0+0.01*sin(3.3e5*x+1.7e5*y))", "set group all sph/rho v_r0",
        "variable ux atom 0.05*sin(4.1e5*x+2.3e5*y+1.0)",
        "variable uy atom 0.05*sin(1.9e5*x+5.3e5*y+2.0)",
        "velocity all set v_ux v_uy NULL units box",
        pair, f"pair_coeff 1 1 1000.0 10.0 0.05 {1.3 * dx}", f"neighbor {0.3 * dx} bin",
        "neigh_modify every 1 delay 0 check yes",
    ]
    if gravity:
        cmds.append("fix g all gravity 9.81 vector 0.6 -0.8 0")
    cmds += list(extra) + ["fix int all sphcast/integrate", "timestep 1e-5", "run 1", "run 0"]
    l = lmp()
    for c in cmds:
        l.command(c)
    x, f, d = gather(l, "x", 3), gather(l, "f", 3), gather(l, "drho", 1)
    l.close()
    return x, f, d


def test_artificial_viscosity_conserves_linear_and_angular_momentum():
    """A central force: total force and total torque vanish (the laminar term, along v_ij,
    does not conserve angular momentum: its torque is the check that the test can fail)."""
    pair = "pair_style sphcast kernel wendland viscosity {} diffusion none"
    torques = {}
    for visc in ("artificial 1.0", "laminar"):
        x, f, _ = cluster(pair.format(visc), gravity=False)
        scale = np.abs(f).sum(0).max()
        assert np.all(np.abs(f.sum(0)) < 1e-12 * scale)
        tz = x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0]
        torques[visc] = abs(tz.sum()) / np.abs(tz).sum()
    assert torques["artificial 1.0"] < 1e-12
    assert torques["laminar"] > 1e-6


@pytest.mark.parametrize("pair", [
    "pair_style sphcast kernel wendland viscosity artificial 0.5 diffusion none",
    "pair_style sphcast kernel cubic diffusion fourtakas 0.1",
    "pair_style sphcast kernel wendland viscosity artificial 0.1 diffusion fourtakas 1",
])
def test_newton_on_off_identical(pair):
    _, f_on, d_on = cluster(pair, boundary="p p p", newton="on")
    _, f_off, d_off = cluster(pair, boundary="p p p", newton="off")
    assert np.abs(f_on - f_off).max() <= 1e-12 * np.abs(f_on).max()
    assert np.abs(d_on - d_off).max() <= 1e-12 * np.abs(d_on).max()


def test_mpi_two_ranks_match_one(tmp_path):
    """Hydrostatic tank with both effects, 100 steps (gravity ramp on) on 1 and 2 ranks."""
    common = dict(ndx=15, steps=100, model="adami", visc="artificial 0.1",
                  diff="fourtakas 0.1")
    run_lmp_cli(HYDRO, dict(common, out="one_dump"), nprocs=1, cwd=tmp_path)
    run_lmp_cli(HYDRO, dict(common, out="two_dump"), nprocs=2, cwd=tmp_path)
    a, b = read_dump_sorted(tmp_path / "one_dump"), read_dump_sorted(tmp_path / "two_dump")
    for k in ("x", "y"):
        assert np.abs(a[k] - b[k]).max() < 1e-9 * 2.0
    fa = np.abs(a["fy"]).max()
    assert np.abs(a["fy"] - b["fy"]).max() < 1e-8 * fa


# ------------------------------------------------------------------ diffusion fourtakas
def column(diff: str, gravity=True, log="none"):
    """A 2D column of water (periodic in x, H = 15 dx, no walls) at rest in hydrostatic
    balance: rho from the Tait EOS with p = rho0 g (H - y). No time integration: drho of the
    step-1 force call is the diffusion term alone (v = 0)."""
    dx, Hc, g, rho0 = 0.02, 0.3, 1.0, 1.0
    c0 = 10.0 * math.sqrt(g * 0.9)
    B = rho0 * c0**2 / 7.0
    cmds = [
        "units si", "dimension 2", "atom_style sph", "boundary p f p", "atom_modify map array",
        f"region box block 0 {10 * dx} {-3 * dx} {Hc + 3 * dx} {-0.5 * dx} {0.5 * dx} units box",
        "create_box 1 box", f"lattice sq {dx} origin 0.5 0.5 0",
        f"region w block 0 {10 * dx} 0 {Hc} INF INF units box", "create_atoms 1 region w",
        f"mass * {rho0 * dx * dx}",
        f"variable rhy atom {rho0}*(1.0+{rho0}*{g}*({Hc}-y)/{B})^(1.0/7.0)",
        "set group all sph/rho v_rhy",
        f"pair_style sphcast kernel cubic diffusion {diff}",
        f"pair_coeff * * {rho0} {c0} 0.0 {1.2 * dx}", f"neighbor {0.3 * dx} bin",
    ]
    if gravity:
        cmds.append(f"fix g all gravity {g} vector 0 -1 0")
    cmds += ["timestep 1e-4", "run 1"]
    l = lmp(log=log)
    for c in cmds:
        l.command(c)
    d, x = gather(l, "drho", 1), gather(l, "x", 3)
    l.close()
    return d, x[:, 1]


def test_fourtakas_leaves_a_hydrostatic_column_alone(record_property):
    """Molteni's term diffuses the hydrostatic density gradient where the kernel support is
    cut (the free surface, the bottom): Fourtakas' term on rho - rho_hydrostatic does not.
    Its residual is the Tait nonlinearity it neglects, (1 - 1/gamma) P/B of Molteni's term:
    zero at the surface, 2 % at this column's bottom."""
    dm, y = column("molteni 0.1")
    df, _ = column("fourtakas 0.1")
    top = y > y.max() - 2.5 * 0.02
    rt = np.abs(df[top]).max() / np.abs(dm[top]).max()
    ra = np.abs(df).max() / np.abs(dm).max()
    record_property("fourtakas_over_molteni_top", rt)
    record_property("fourtakas_over_molteni_all", ra)
    print(f"\nhydrostatic column max|drho| fourtakas/molteni: top rows {rt:.2e}, all {ra:.2e}")
    assert np.abs(dm).max() > 1e-3
    assert rt < 2e-3
    assert ra < 0.03


def test_fourtakas_without_gravity_is_molteni(tmp_path):
    """No fix gravity: g = 0, the same drho as molteni, and a warning says so."""
    log = str(tmp_path / "log.fk")
    df, _ = column("fourtakas 0.1", gravity=False, log=log)
    dm, _ = column("molteni 0.1", gravity=False)
    assert np.abs(dm).max() > 1e-3
    assert np.array_equal(df, dm)
    assert "diffusion fourtakas without fix gravity" in open(log).read()


# ------------------------------------------------------------------ hydrostatic tank
def tank_profile(diff: str, ndx: int = 30) -> dict:
    """Hydrostatic tank (Adami wall, dx = H/30, to t = 3): per-row (dx thick) mean pressure
    against rho0 g (H - y), and the pressure noise: RMS of each particle's pressure about its
    row's mean, over all the fluid, in units of rho0 g H."""
    r = hydrostatic("adami", dim=2, ndx=ndx, tend=3.0, diff=diff)
    Hd = 0.9
    dx = Hd / ndx
    y, p = r["y"], r["p"]
    row = np.floor(y / dx).astype(int)
    pm = np.zeros_like(p)
    err = []
    for k in np.unique(row):
        s = row == k
        pm[s] = p[s].mean()
        err.append(abs(p[s].mean() - (Hd - y[s]).mean()) / Hd)
    r["row_err_max"] = float(max(err))
    r["noise"] = float(np.sqrt(((p - pm) ** 2).mean()) / Hd)
    return r


@pytest.fixture(scope="module")
def tanks():
    return {d: tank_profile(d) for d in ("none", "molteni 0.1", "fourtakas 0.1")}


def test_hydrostatic_tank_fourtakas_profile_and_noise(tanks, record_property):
    fk, mo, no = tanks["fourtakas 0.1"], tanks["molteni 0.1"], tanks["none"]
    for name, r in tanks.items():
        key = name.split()[0]
        for k in ("rms_p", "row_err_max", "noise", "vmax"):
            record_property(f"{key}_{k}", r[k])
        print(f"\ntank {name:14s}: rms p {r['rms_p']:.4f}, worst row {r['row_err_max']:.4f}, "
              f"noise {r['noise']:.2e}, vmax {r['vmax']:.4f}", end="")
    print(f"\nnoise factor: none/fourtakas {no['noise'] / fk['noise']:.2f}, "
          f"molteni/fourtakas {mo['noise'] / fk['noise']:.2f}")
    assert fk["rms_p"] < 0.02 and fk["row_err_max"] < 0.02    # the profile within 2 %
    assert fk["inside"] == 0 and fk["vmax"] < 0.01
    assert fk["noise"] < 0.8 * no["noise"]
    assert fk["noise"] < 0.9 * mo["noise"]
    assert fk["row_err_max"] < mo["row_err_max"]    # molteni bends the profile at the bottom


def test_hydrostatic_tank_3d_with_both_effects():
    """3D tank (dx = H/10, cubic h = 1.3 dx), artificial viscosity and fourtakas: the 3D
    instances run, the profile stays within 2 %, nothing crosses the walls."""
    r = hydrostatic("adami", dim=3, ndx=10, tend=1.5, kernel="cubic", hfac=1.3,
                    visc="artificial 0.1", diff="fourtakas 0.1")
    assert np.all(np.isfinite(r["p"]))
    assert r["rms_p"] < 0.02 and r["inside"] == 0


# ------------------------------------------------------------------ dam break
@pytest.mark.parametrize("visc,diff,slip", [
    ("none", "none", "free"), ("artificial 0.02", "none", "free"),
    ("artificial 0.1", "none", "free"), ("artificial 0.02", "molteni 0.1", "free"),
    ("artificial 0.02", "fourtakas 0.1", "free"),
    ("artificial 0.02", "none", "no"),    # the artificial viscosity across the no-slip wall
])
def test_inviscid_dambreak_stable(visc, diff, slip, record_property):
    """Inviscid (mu unused) Martin & Moyce dam break, a/dx = 20, Adami wall, to T = 3: no lost
    particle (the deck stops on a loss), none inside a wall; front error against M&M."""
    r = dambreak(20, Tend=3.0, visc=visc, diff=diff, slip=slip)
    for k in ("mean_rel_err", "max_rel_err", "height_mean_rel_err", "wall_s"):
        record_property(k, r[k])
    print(f"\ndam break visc {visc}, diff {diff}, slip {slip}: front mean "
          f"{r['mean_rel_err']:.4f} max {r['max_rel_err']:.4f} ({r['n_points']} points), "
          f"height {r['height_mean_rel_err']:.4f}")
    assert r["n_water"] == 20 * 40
    assert r["penetrated"] == 0
    assert np.all(np.isfinite(r["Z"])) and r["T"][-1] >= 3.0
    assert r["n_points"] >= 10
    # Without density diffusion the front is 2.0-2.3 % late with walls that never pull on
    # fluid in tension (fix sphcast/wall tension no) and 1.3 % with tension yes (the deck's
    # default); with diffusion 0.5-0.6 %. The limits for the runs without diffusion are
    # therefore 3 % (mean) and 5 % (max; 4.0 % measured with slip no).
    limit, max_limit = (0.03, 0.05) if diff == "none" else (0.02, 0.04)
    assert r["mean_rel_err"] < limit and r["max_rel_err"] < max_limit


def test_dambreak_fourtakas_damps_the_noise(tmp_path):
    """Largest density deviation max |rho/rho0 - 1| over the dam break run (thermo f_int[3]):
    fourtakas like molteni, below half of none."""
    import sphcast
    from sphcast.io import find_input as find_deck

    num = re.compile(r"^\s*-?[0-9.]+(e[-+]?[0-9]+)?$", re.I)

    def max_dev(diff):
        log = str(tmp_path / f"log.{diff.split()[0]}")
        l = sphcast.lammps(["-screen", "none", "-log", log, "-nocite", "-var", "ndx", "20",
                            "-var", "diff", diff, "-var", "visc", "none", "-var", "Tend", "3.0",
                            "-var", "out", str(tmp_path / "f")])
        l.file(str(find_deck("dambreak/in.dambreak")))
        l.close()
        rows = [w for w in (s.split() for s in open(log))
                if len(w) == 7 and all(num.match(x) for x in w)]
        assert len(rows) > 5
        return max(float(r[6]) for r in rows)

    dev = {d: max_dev(d) for d in ("none", "molteni 0.1", "fourtakas 0.1")}
    print("\nmax |rho/rho0-1|: " + ", ".join(f"{k} {v:.4f}" for k, v in dev.items()))
    assert dev["fourtakas 0.1"] < 0.5 * dev["none"]


# ------------------------------------------------------------------ argument errors
BOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 1 box",
]
ERROR_CASES = [
    ("viscosity artificial", ["Pair style sphcast", "viscosity artificial", "needs a value ALPHA"]),
    ("viscosity artificial 0", ["Pair style sphcast", "viscosity artificial 0", "(0,1]"]),
    ("viscosity artificial 1.5", ["Pair style sphcast", "viscosity artificial 1.5", "(0,1]"]),
    ("viscosity artificial -0.1", ["Pair style sphcast", "viscosity artificial -0.1", "(0,1]"]),
    ("viscosity artificial strong", ["Pair style sphcast", "viscosity artificial value strong",
                                     "not a number"]),
    ("viscosity artificial 1e400", ["Pair style sphcast", "1e400", "range of a double"]),
    ("viscosity monaghan 0.1", ["Pair style sphcast", "unknown viscosity monaghan",
                                "artificial ALPHA"]),
    ("diffusion fourtakas", ["Pair style sphcast", "diffusion fourtakas", "needs a value DELTA"]),
    ("diffusion fourtakas 0", ["Pair style sphcast", "diffusion fourtakas 0", "(0,1]"]),
    ("diffusion fourtakas 2", ["Pair style sphcast", "diffusion fourtakas 2", "(0,1]"]),
    ("diffusion fourtakas tiny", ["Pair style sphcast", "diffusion fourtakas value tiny",
                                  "not a number"]),
    ("diffusion fourtakas 1e400", ["Pair style sphcast", "1e400", "range of a double"]),
    ("diffusion antuono 0.1", ["Pair style sphcast", "unknown diffusion antuono",
                               "fourtakas DELTA"]),
]


@pytest.mark.parametrize("args,words", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_pair_style_errors(args, words):
    expect_error(BOX + ["pair_style sphcast kernel cubic " + args], words)


def test_last_viscosity_keyword_wins():
    """viscosity artificial A, then viscosity laminar: the laminar forces (and back)."""
    v1, v2 = (0.3, -0.1), (-0.2, -0.4)
    assert np.array_equal(pair_forces("artificial 0.5 viscosity laminar", v1, v2),
                          pair_forces("laminar", v1, v2))
    assert np.array_equal(pair_forces("laminar viscosity artificial 0.5", v1, v2),
                          pair_forces("artificial 0.5", v1, v2))
