"""fix sphcast/thermal: conduction against erf, the solidification front against
the two-phase Neumann solution, Newton cooling into the mould with the exact interface
area, the energy balance, pour temperature of the inlet's new particles, restart, two MPI
ranks, and every error message. The analytic solutions and the runs are those of
``sphcast thermal-check`` (the cases on inputs/thermal/in.bar)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECKS, INPUTS, expect_error, gather, lmp, read_dump_sorted, run_lmp_cli

from sphcast.verify import thermal_check as tc

BAR = INPUTS / "thermal" / "in.bar"


# ------------------------------------------------------------------ the exact solutions
def test_neumann_root():
    """The Neumann root solves its equation; with St_l = 0 the one-phase value 0.6201 of
    St = 1 (Carslaw & Jaeger's table: lambda e^{l^2} erf(l) = St/sqrt(pi))."""
    lam = tc.neumann_lambda(1.0, 0.0)
    assert lam == pytest.approx(0.62006, abs=1e-4)
    assert lam * math.exp(lam ** 2) * math.erf(lam) == pytest.approx(1.0 / math.sqrt(math.pi), rel=1e-10)
    assert tc.neumann_lambda(1.0, 0.2) < lam    # superheat slows the front


# ------------------------------------------------------------------ physics
@pytest.mark.parametrize("kernel", ["cubic", "wendland"])
def test_conduction_matches_erf(kernel):
    """Two halves at 100 and 0, alpha = 1e-6 m^2/s, dx = 1 mm, h = 1.2 dx, dt = 0.1 s
    (diffusion number 0.07): max |T - T_erf| below 2 % of the jump at t = 50 and 100 s."""
    r = tc.erf_case(kernel=kernel, times=(50.0, 100.0))
    assert r["max_err"] < 0.02, r["err"]


def test_solidification_front_matches_neumann():
    """Pure metal (liquidus = solidus = 0), chill at -100 in perfect contact, liquid at 20,
    St_s = 1, St_l = 0.2 (lambda = 0.5497): solid thickness within 5 % of 2 lambda sqrt(alpha t)
    at t = 200 and 400 s (about 15 and 22 dx)."""
    r = tc.stefan_case(times=(200.0, 400.0))
    assert r["lambda"] == pytest.approx(0.54972, abs=1e-4)
    assert r["max_err"] < 0.05, (r["X"], r["X_exact"])
    # behind the front solid, ahead liquid
    xs, T, fs = (np.array(a) for a in r["profiles"][-1])
    assert fs[xs < 0.7 * r["X"][-1]].min() == 1.0
    assert fs[xs > 1.3 * r["X"][-1]].max() == 0.0


def test_newton_cooling_into_the_mould():
    """Slab 6 dx thick at 100 next to a wall at 0, htc 100 W/m^2/K, k = 100 (Bi = 0.006):
    the heat flow of the first step is htc A dT to 1e-9 (the lattice interface area is
    exact), the mean T follows exp(-htc t/(rho cp L)) within 1 % to t = 30 s (T - Tw down to
    61 %), and enthalpy + heat lost to the mould is conserved to 1e-10."""
    r = tc.newton_case(t_end=30.0)
    assert r["q_err"] < 1e-9, (r["q1"], r["q_exact"])
    assert r["max_err"] < 0.01, r["err"]
    assert r["energy"] < 1e-10


def test_every_n_updates_over_the_elapsed_time():
    """every 5 advances T over the 5 steps elapsed: the erf profile of every 1 within 0.1 %
    of the jump after 100 s, and nothing changes between updates."""
    res = []
    for n in (1, 5):
        th = (f"pour 0 init v_T0 k 1 cp 1000 latent 0 liquidus -1000 solidus -1000 stop none "
              f"viscosity none every {n}")
        l = tc.open_bar({"nx": 40, "ny": 4, "th": th, "dt": 0.02, "init": "100.0*(x<0.02)"})
        l.command("run 5000")
        res.append(tc.metal_state(l)["T"])
        if n == 5:
            l.command("run 4")
            assert np.array_equal(tc.metal_state(l)["T"], res[-1])
        l.close()
    assert np.abs(res[0] - res[1]).max() < 0.1
    assert np.abs(res[0] - res[1]).max() > 0.0


@pytest.mark.parametrize("kernel,hfac", [("cubic", 1.2), ("wendland", 1.5)])
def test_interface_area_exact_3d(kernel, hfac):
    """3D slab (6 x 4 x 4 particles) next to 3 wall layers, periodic in y and z: the heat
    flow to the wall is htc A dT (A = 16 mm^2) to 1e-12 for both kernels and supports."""
    l = lmp()
    for c in ["units si", "dimension 3", "atom_style sph", "boundary f p p", "atom_modify map array",
              "region box block -0.006 0.008 0 0.004 0 0.004", "create_box 2 box",
              "lattice sc 0.001 origin 0.5 0.5 0.5",
              "region rm block 0 0.006 INF INF INF INF units box",
              "region rw block -0.003 0 INF INF INF INF units box",
              "create_atoms 1 region rm", "create_atoms 2 region rw", "mass * 1.0e-6",
              "set group all sph/rho 1000", "group metal type 1", "group wall type 2",
              f"pair_style sphcast kernel {kernel} diffusion none", f"pair_coeff * * 1000 10 0.01 {hfac * 1e-3}",
              "neighbor 0.0003 bin", "neigh_modify exclude type 2 2", "timestep 1e-3",
              "fix th metal sphcast/thermal pour 100 k 100 cp 1000 latent 0 liquidus -1000 "
              "solidus -1000 stop none viscosity none wall wall 0 100", "run 1"]:
        l.command(c)
    q = l.extract_fix("th", 0, 1, 6)
    l.close()
    assert q == pytest.approx(100.0 * 0.004 * 0.004 * 100.0, rel=1e-12)


def test_conduction_conserves_energy_and_perfect_wall_balance():
    """Perfect-contact chill: metal enthalpy + heat conducted into the chill is constant."""
    l = tc.open_bar({"nx": 20, "ny": 4, "th": "pour 20 k 1 cp 1000 latent 1e5 liquidus 0 "
                     "solidus 0 stop none viscosity none wall wall -100 perfect"})
    l.command("run 1")
    e0 = l.extract_fix("th", 0, 1, 8) + l.extract_fix("th", 0, 1, 7)
    l.command("run 500")
    e1 = l.extract_fix("th", 0, 1, 8) + l.extract_fix("th", 0, 1, 7)
    assert l.extract_fix("th", 0, 1, 7) > 0.0
    l.close()
    assert abs(e1 / e0 - 1.0) < 1e-11


def test_output_columns_and_vector():
    """f_th[1] is T, f_th[2] fs; the global vector has mean/min/max T, max/mean fs, held."""
    l = tc.open_bar({"nx": 10, "ny": 4, "init": "x*1000.0-10.0",
                     "th": "init v_T0 k 1 cp 1000 latent 1e5 liquidus 5 solidus -5 stop 0.5"})
    l.command("run 0")
    s = tc.metal_state(l)
    assert s["T"] == pytest.approx(-10.0 + 1000.0 * s["x"], abs=1e-9)
    assert s["fs"] == pytest.approx(np.clip((5.0 - s["T"]) / 10.0, 0.0, 1.0), abs=1e-12)
    v = [l.extract_fix("th", 0, 1, i) for i in range(9)]
    assert v[1] == pytest.approx(s["T"].min()) and v[2] == pytest.approx(s["T"].max())
    assert v[3] == pytest.approx(s["fs"].max())
    assert v[5] == (s["fs"] >= 0.5).sum()
    l.close()


def test_held_particles_and_mush_viscosity():
    """Moving metal, T from -10.5 (fs 0.525) at the first column upward: the particles
    with fs >= stop end every step at rest; without stop they move."""
    th = "init v_T0 k 1 cp 1000 latent 1e4 liquidus 0 solidus -20 stop 0.5 viscosity kd 100"
    runs = []
    for t in (th, th.replace("stop 0.5 viscosity kd 100", "stop none viscosity none")):
        l = tc.open_bar({"nx": 10, "ny": 4, "move": "yes", "dt": 1e-5, "init": "3000.0*x-12.0",
                         "th": t})
        l.command("run 20")
        runs.append((gather(l, "x", 3), gather(l, "v", 3), l.extract_fix("th", 0, 1, 5)))
        l.close()
    (x, v, nheld), (x2, v2, _) = runs
    first = (x[:, 0] > 0.0) & (x[:, 0] < 0.001)
    assert first.sum() == 4 and nheld == 4
    assert np.abs(v[first]).max() == 0.0
    assert np.abs(v2[first]).max() > 1e-4
    assert np.abs(v[(x[:, 0] > 0.002)]).max() > 1e-4


def test_viscosity_factor_krieger_dougherty():
    """The mush drag is the Krieger-Dougherty factor: with stop none (fs_max = 1) and a
    uniform fs = 0.2 the extra force is (0.8^-2.5 - 1) times the pair's laminar force."""
    base = {"nx": 8, "ny": 4, "move": "yes", "dt": 1e-5, "init": "0.0-4.0"}
    th = "init v_T0 k 1 cp 1000 latent 1e4 liquidus 0 solidus -20 stop none viscosity {}"
    fs = {}
    for v in ("none", "kd 1000"):
        l = tc.open_bar(dict(base, th=th.format(v)))
        l.command("run 0")
        fs[v] = gather(l, "f", 3)
        l.close()
    # pair laminar alone (mu = 0.01) vs none: run the pair with mu = 0
    l = tc.open_bar(dict(base, th=th.format("none")))
    l.command("pair_coeff * * 1000.0 10.0 0.0 0.0012")
    l.command("run 0")
    f0 = gather(l, "f", 3)
    l.close()
    lam = fs["none"] - f0                       # the pair's laminar viscous force
    extra = fs["kd 1000"] - fs["none"]
    k = 0.8 ** -2.5 - 1.0
    typ_metal = np.abs(lam).max()
    assert typ_metal > 0
    # metal-metal pairs only carry the extra term: compare far from the wall
    l = tc.open_bar(dict(base, th=th.format("none")))
    x = gather(l, "x", 3)
    l.close()
    far = x[:, 0] > 0.004
    assert np.allclose(extra[far], k * lam[far], rtol=1e-8, atol=1e-12 * typ_metal)


def test_inlet_particles_get_the_pour_temperature():
    """fix sphcast/inlet creates particles between steps: every one gets the pour T."""
    l = lmp({"steps": 0})
    l.file(str(DECKS / "in.inlet"))
    l.command("fix th metal sphcast/thermal pour 700 stop none")
    l.command("run 200")
    n = l.get_natoms()
    assert n > 100
    s = tc.metal_state(l)
    assert len(s["T"]) == n
    assert np.all(s["T"] == pytest.approx(700.0, abs=1e-9))
    assert np.all(s["fs"] == 0.0)
    l.close()


# ------------------------------------------------------------------ restart, MPI
MOVING = {"nx": 12, "ny": 4, "move": "yes", "dt": 1e-5, "init": "3000.0*x-12.0",
          "th": "init v_T0 k 90 cp 1000 latent 1e4 liquidus 0 solidus -20 stop 0.5 "
                "viscosity kd 100 wall wall -100 2000"}


def state(l):
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
    ids = np.array(l.numpy.extract_atom("id")[:l.extract_setting("nlocal")])
    tf = np.array(l.numpy.extract_fix("th", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:len(ids), :2])
    return [tf[np.argsort(ids)], gather(l, "x", 3), gather(l, "v", 3)]


def test_restart_continues_exactly(tmp_path):
    """Moving, mushy metal with an htc wall: 200 steps equal 100 + restart + 100 to 1e-12."""
    l = tc.open_bar(MOVING)
    l.command("run 200")
    ref = state(l)
    l.close()
    rf = str(tmp_path / "th.restart")
    l = tc.open_bar(MOVING)
    l.command("run 100")
    l.command(f"write_restart {rf}")
    l.close()
    l = lmp()
    for c in [f"read_restart {rf}", "pair_style sphcast kernel cubic diffusion none",
              "pair_coeff * * 1000.0 10.0 0.01 0.0012", "neighbor 0.0003 bin",
              "neigh_modify every 1 delay 0 check yes exclude type 2 2",
              "variable T0 atom 1.0e6",    # must not be used again: the start field is set
              "fix int metal sphcast/integrate", f"fix th metal sphcast/thermal {MOVING['th']}",
              "run 100"]:
        l.command(c)
    got = state(l)
    l.close()
    assert np.abs(ref[0][:, 0]).max() > 0
    for a, b in zip(ref, got):
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(a).max(), 1e-30)


def test_two_ranks_match_one(tmp_path):
    """The same moving, mushy, wall-cooled bar on 1 and on 2 ranks (2 x 1 grid): the same
    temperatures and solid fractions to 1e-10 after 100 steps."""
    res = []
    for np_, procs in ((1, "* * *"), (2, "2 1 1")):
        out = tmp_path / f"th{np_}.dump"
        p = run_lmp_cli(BAR, dict(MOVING, steps=100, dump="yes", out=out, procs=procs), nprocs=np_,
                        cwd=tmp_path)
        if np_ == 2:
            nloc = next(s for s in p.stdout.splitlines() if s.startswith("Nlocal:")).split()
            assert float(nloc[nloc.index("min") - 1]) > 0
        res.append(read_dump_sorted(out))
    a, b = res
    assert np.array_equal(a["id"], b["id"])
    Ta, Tb = a["f_th[1]"], b["f_th[1]"]
    assert np.abs(Ta - Tb).max() <= 1e-10 * np.abs(Ta).max()
    assert np.abs(a["f_th[2]"] - b["f_th[2]"]).max() <= 1e-10
    assert np.abs(Ta - (3000.0 * a["x"] - 12.0)).max() > 1e-6    # it did cool


def test_newton_off_matches_on():
    """The half-list bookkeeping without newton (pairs with ghosts on both sides): the same
    temperatures and velocities as with newton on, to 1e-12."""
    res = []
    for nw in ("on", "off"):
        l = tc.open_bar(dict(MOVING, newton=nw))
        l.command("run 50")
        res.append(state(l))
        l.close()
    for a, b in zip(*res):
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(a).max(), 1e-30)


# ------------------------------------------------------------------ errors
BASE = ["units si", "dimension 2", "atom_style sph", "boundary f p p",
        "region box block 0 0.01 0 0.004 -0.0005 0.0005", "create_box 2 box",
        "lattice sq 0.001 origin 0.5 0.5 0", "create_atoms 1 box", "mass * 1.0e-3",
        "set group all sph/rho 1000", "region rw block 0 0.002 INF INF INF INF units box",
        "set region rw type 2", "group metal type 1", "group wall type 2",
        "pair_style sphcast kernel cubic diffusion none", "pair_coeff * * 1000 10 0.01 0.0012", "neighbor 0.0003 bin"]
FIX = "fix th metal sphcast/thermal "

CTOR_ERRORS = [
    ("pour 700 colour red", ["unknown keyword colour"]),
    ("pour", ["keyword pour needs 1 value"]),
    ("wall wall 200", ["keyword wall needs 3 value"]),
    ("pour hot", ["pour value hot is not a number"]),
    ("k 0", ["k 0 must be > 0"]),
    ("cp -1", ["cp -1 must be > 0"]),
    ("latent -5", ["latent -5 must be >= 0"]),
    ("liquidus 500 solidus 600", ["liquidus 500 is below solidus 600"]),
    ("stop 1.5", ["stop 1.5 must be in (0,1] or none"]),
    ("viscosity kd 0.5", ["viscosity kd 0.5 must be >= 1"]),
    ("viscosity strong", ["unknown viscosity strong"]),
    ("every 0", ["every 0 must be >= 1"]),
    ("every 1.5", ["every 1.5 is not an integer"]),
    ("dx 0", ["dx 0 must be > 0"]),
    ("init T0", ["init T0 is not an atom-style variable"]),
    ("wall mould 200 2000", ["wall group mould does not exist"]),
    ("wall metal 200 2000", ["wall group metal is the metal group"]),
    ("wall wall 200 -3", ["wall htc -3 must be > 0"]),
]


@pytest.mark.parametrize("args,words", CTOR_ERRORS, ids=[c[0] for c in CTOR_ERRORS])
def test_keyword_errors(args, words):
    expect_error(BASE + [FIX + args], ["Fix sphcast/thermal"] + words)


def test_requires_atom_style_sph():
    expect_error(["units si", "atom_style atomic", "region b block 0 1 0 1 0 1",
                  "create_box 1 b", "group metal type 1", FIX],
                 ["Fix sphcast/thermal requires atom_style sph"])


def test_requires_pair_sphcast():
    cmds = [c for c in BASE if not c.startswith("pair_")] + ["pair_style zero 0.003",
                                                           "pair_coeff * *", FIX, "run 0"]
    expect_error(cmds, ["Fix sphcast/thermal requires pair_style sphcast"])


def test_only_one_fix():
    expect_error(BASE + [FIX, "fix th2 metal sphcast/thermal", "run 0"],
                 ["only one sphcast/thermal fix"])


def test_wall_overlaps_metal():
    expect_error(BASE + ["group both union metal wall", "fix th both sphcast/thermal wall wall 200 2000",
                         "run 0"], ["wall group wall overlaps the metal group both"])


def test_init_variable_missing_or_not_atom_style():
    expect_error(BASE + [FIX + "init v_nothere", "run 0"], ["init variable nothere does not exist"])
    expect_error(BASE + ["variable c equal 3.0", FIX + "init v_c", "run 0"],
                 ["init variable c is not atom-style"])


def test_force_fix_after_thermal():
    expect_error(BASE + [FIX, "fix g metal gravity 9.81 vector 0 -1 0", "run 0"],
                 ["fix g gravity adds forces after this fix"])


def test_diffusion_number_warning(tmp_path):
    log = tmp_path / "log"
    l = lmp(log=str(log))
    for c in BASE + ["timestep 1.0", FIX + "k 100 wall wall 200 2000", "run 0"]:
        l.command(c)
    l.close()
    txt = log.read_text()
    assert "diffusion number" in txt and "wall number" in txt
