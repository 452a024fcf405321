"""fix sphcast/inlet: layers on the dx lattice, the injected volume Q t within one layer, the
mass exact, no overlaps, unique IDs, the same particles on 1 and 2 ranks, restart, errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import DECKS, expect_error, lmp, read_dump_sorted, run_lmp_cli

DX = 0.001
RHO0 = 1000.0
H = 1.3 * DX
C0 = 10.0
DT = 0.25 * H / C0
DISC = "shape disc 0 0 0 0 0 -1 0.008"       # 52 lattice points
RECT = "shape rect 0 0 0 0 0 -1 0.006 0.004"  # 6 x 4 = 24 lattice points

BOX = [
    "units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
    "region box block -0.006 0.006 -0.006 0.006 -0.04 0.002", "create_box 1 box",
    f"mass 1 {RHO0 * DX**3!r}",
]
PAIR = BOX + ["pair_style sphcast kernel wendland viscosity none diffusion none",
              f"pair_coeff 1 1 {RHO0} {C0} 0.0 {H!r}"]
SETUP = PAIR + [f"neighbor {0.3 * DX!r} bin", "neigh_modify every 1 delay 0 check yes",
                f"timestep {DT!r}", "group metal type 1", "fix int metal sphcast/integrate"]


def inlet_run(patch: str, rate: str, steps: int, extra: str = "", setup=SETUP):
    l = lmp()
    for c in setup + [f"fix in metal sphcast/inlet 1 dx {DX} {patch} {rate} {extra}",
                      f"run {steps}"]:
        l.command(c)
    return l


def state(l):
    n = l.get_natoms()
    x = np.array(l.gather_atoms("x", 1, 3)).reshape(n, 3)
    v = np.array(l.gather_atoms("v", 1, 3)).reshape(n, 3)
    ids = np.array(l.gather_atoms("id", 0, 1))
    vec = [l.extract_fix("in", 0, 1, i) for i in range(4)]
    return x, v, ids, vec


def layer_levels(x):
    return np.unique(np.round(x[:, 2], 12))


@pytest.mark.parametrize("patch,npoints", [(DISC, 52), (RECT, 24)], ids=["disc", "rect"])
def test_flow_volume_mass_ids(patch, npoints):
    q, steps = 2.0e-5, 1000
    l = inlet_run(patch, f"flow {q}", steps)
    x, v, ids, (count, vol, mass, layers) = state(l)
    t = l.get_thermo("time")
    assert t == pytest.approx(steps * DT, rel=1e-12)
    vlayer = npoints * DX**3
    assert layers >= 2
    assert count == layers * npoints == l.get_natoms() == len(x)
    assert vol == pytest.approx(count * DX**3, rel=1e-14)
    assert q * t - vlayer < vol <= q * t * (1 + 1e-12)        # Q t within one layer
    m = l.numpy.extract_atom("mass")[1]
    assert mass == count * m                                    # exact
    assert len(np.unique(ids)) == len(ids) and ids.min() == 1 and ids.max() == len(ids)
    # every particle moves at V = Q / (N dx^2) along -z
    assert np.allclose(v[:, 2], -q / (npoints * DX**2), rtol=1e-12, atol=0)
    assert np.all(v[:, :2] == 0.0)
    d, _ = cKDTree(x).query(x, k=2)
    assert d[:, 1].min() >= 0.99 * DX
    # the layers are dx apart; the newest one has not passed the patch plane by a layer
    z = layer_levels(x)
    assert len(z) == layers
    assert np.allclose(np.diff(z), DX, rtol=0, atol=1e-12)
    assert -DX <= z.max() <= 0.0
    l.close()


def test_velocity_mode_spacing_exactly_dx():
    vel = 0.4
    l = inlet_run(RECT, f"velocity {vel}", 1000)
    x, v, ids, (count, vol, mass, layers) = state(l)
    t = l.get_thermo("time")
    assert layers == np.floor(t * vel / DX + 1e-9)
    z = layer_levels(x)
    assert np.allclose(np.diff(z), DX, rtol=0, atol=1e-12)
    assert np.allclose(v[:, 2], -vel, rtol=1e-14)
    # the rect lattice: 6 x 4 points at (i + 1/2) dx from the centre
    top = x[np.isclose(x[:, 2], z.max(), atol=1e-12)]
    assert sorted(set(np.round(top[:, 0] / DX, 9))) == [-2.5, -1.5, -0.5, 0.5, 1.5, 2.5]
    assert sorted(set(np.round(top[:, 1] / DX, 9))) == [-1.5, -0.5, 0.5, 1.5]
    l.close()


def test_several_layers_in_one_step():
    """A layer time below dt: several layers per step, still dx apart, none lost."""
    vel = 2.5 * DX / DT
    l = inlet_run(RECT, f"velocity {vel!r}", 4)
    x, v, ids, (count, vol, mass, layers) = state(l)
    assert layers == np.floor(4 * 2.5 + 1e-9) == 10
    z = layer_levels(x)
    assert len(z) == 10 and np.allclose(np.diff(z), DX, rtol=0, atol=1e-12)
    d, _ = cKDTree(x).query(x, k=2)
    assert d[:, 1].min() >= 0.99 * DX
    l.close()


def test_disc_with_oblique_normal():
    l = inlet_run("shape disc -0.003 0 0 1 0 -1 0.006", "velocity 0.4", 300)
    x, v, ids, (count, vol, mass, layers) = state(l)
    n = np.array([1.0, 0.0, -1.0]) / np.sqrt(2.0)
    assert layers >= 3 and count == l.get_natoms()
    assert np.allclose(v, 0.4 * n, rtol=0, atol=1e-14)
    s = np.unique(np.round(x @ n, 12))
    assert np.allclose(np.diff(s), DX, rtol=0, atol=1e-12)
    d, _ = cKDTree(x).query(x, k=2)
    assert d[:, 1].min() >= 0.99 * DX
    l.close()


def test_until_volume_and_until_time():
    vlayer = 24 * DX**3
    l = inlet_run(RECT, "velocity 0.4", 1000, f"until/volume {3.5 * vlayer!r}")
    assert l.extract_fix("in", 0, 1, 3) == 3 and l.get_natoms() == 72
    assert l.extract_fix("in", 0, 1, 5) == 0.0              # f_in[6]: the pour is over
    l.close()
    t_layer = DX / 0.4
    l = inlet_run(RECT, "velocity 0.4", 1000, f"until/time {4.5 * t_layer!r}")
    assert l.extract_fix("in", 0, 1, 3) == 4 and l.get_natoms() == 96
    assert l.extract_fix("in", 0, 1, 5) == 0.0
    l.close()
    l = inlet_run(RECT, "velocity 0.4", 10, f"until/time {4.5 * t_layer!r}")
    assert l.extract_fix("in", 0, 1, 5) == pytest.approx(0.4 * 24 * DX**2, rel=1e-12)
    l.close()


def test_rho_keyword_and_default():
    l = inlet_run(RECT, "velocity 0.4", 100)
    assert np.all(np.array(l.gather_atoms("rho", 1, 1)) == RHO0)
    l.close()
    # on the step of the first layer: equal velocities, so drho = 0 and rho is the given one
    first = int(np.ceil(DX / 0.4 / DT))
    l = inlet_run(RECT, "velocity 0.4", first, "rho 1002.5")
    rho = np.array(l.gather_atoms("rho", 1, 1))
    assert len(rho) == 24 and np.all(rho == 1002.5)
    l.close()


def test_run_after_run_continues_schedule():
    a = inlet_run(DISC, "flow 2.0e-5", 500)
    a.command("run 500")
    b = inlet_run(DISC, "flow 2.0e-5", 1000)
    assert a.get_natoms() == b.get_natoms()
    xa, xb = state(a)[0], state(b)[0]
    # the same up to the rounding of the run's start time (update->atime)
    assert np.allclose(xa[np.lexsort(xa.T)], xb[np.lexsort(xb.T)], rtol=0, atol=1e-15)
    a.close()
    b.close()


def test_restart_continues_schedule(tmp_path):
    straight = inlet_run(DISC, "flow 2.0e-5", 200)
    rfile = tmp_path / "inlet.restart"
    first = inlet_run(DISC, "flow 2.0e-5", 100)
    n100 = first.get_natoms()
    first.command(f"write_restart {rfile}")
    first.close()
    l = lmp()
    for c in [f"read_restart {rfile}", "pair_style sphcast kernel wendland viscosity none diffusion none",
              f"pair_coeff 1 1 {RHO0} {C0} 0.0 {H!r}", f"neighbor {0.3 * DX!r} bin",
              "neigh_modify every 1 delay 0 check yes", "fix int metal sphcast/integrate",
              f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow 2.0e-5", "run 100"]:
        l.command(c)
    assert n100 == 52 and straight.get_natoms() == 104
    assert l.get_natoms() == straight.get_natoms()
    assert l.extract_fix("in", 0, 1, 3) == straight.extract_fix("in", 0, 1, 3) == 2
    assert l.extract_fix("in", 0, 1, 2) == straight.extract_fix("in", 0, 1, 2)
    xa, xb = state(l)[0], state(straight)[0]
    assert np.allclose(xa[np.lexsort(xa.T)], xb[np.lexsort(xb.T)], rtol=0, atol=1e-15)
    l.close()
    straight.close()


@pytest.mark.parametrize("shape,mode", [("disc", "flow"), ("rect", "flow"), ("disc", "var")])
def test_two_ranks_same_particles(tmp_path, shape, mode):
    out = {}
    for np_ in (1, 2):
        dump = tmp_path / f"inlet{np_}.dump"
        p = run_lmp_cli(DECKS / "in.inlet", {"shape": shape, "mode": mode, "steps": 1000,
                                             "dump": "yes", "out": dump,
                                             "procs": "1 1 1" if np_ == 1 else "2 1 1"},
                        nprocs=np_, cwd=tmp_path)
        # on 2 ranks the x = 0 cut runs through the patch: both ranks own particles
        nloc = next(s for s in p.stdout.splitlines() if s.startswith("Nlocal:")).split()
        assert float(nloc[nloc.index("min") - 1]) > 0
        line = next(s for s in p.stdout.splitlines() if s.startswith("INLET"))
        w = line.split()
        out[np_] = (int(float(w[4])), int(w[8]), read_dump_sorted(dump))
    (c1, n1, d1), (c2, n2, d2) = out[1], out[2]
    assert c1 == c2 == n1 == n2 == len(d1["id"]) == len(d2["id"]) > 0
    assert len(np.unique(d2["id"])) == len(d2["id"])
    a = np.column_stack([d1["x"], d1["y"], d1["z"]])
    b = np.column_stack([d2["x"], d2["y"], d2["z"]])
    a, b = a[np.lexsort(np.round(a, 9).T)], b[np.lexsort(np.round(b, 9).T)]
    if mode == "var":
        # a falling rate lets the layers draw apart under tension: forces, summed in another
        # order on 2 ranks, so the same particles to rounding rather than to the bit
        assert np.allclose(a, b, rtol=0, atol=1e-12)
    else:
        assert np.array_equal(a, b)


# ---------------------------------------------------------------- errors
FIX = "fix in metal sphcast/inlet"
ERROR_CASES = [
    (f"{FIX} 1 dx 0.001 shape disc 0 0 0 0 0 -1", ["fix sphcast/inlet", "missing"]),
    (f"{FIX} 1 dx 0.001 shape rect 0 0 0 0 0 -1 0.004", ["fix sphcast/inlet", "missing"]),
    (f"{FIX} 1 dx 0.001 shape square 0 0 0 0 0 -1 0.004 velocity 1",
     ["Fix sphcast/inlet", "shape square"]),
    (f"{FIX} 1 dx 0 {DISC} velocity 1", ["Fix sphcast/inlet", "dx 0"]),
    (f"{FIX} 1 dx -0.001 {DISC} velocity 1", ["Fix sphcast/inlet", "dx -0.001"]),
    (f"{FIX} 1 dx fine {DISC} velocity 1", ["Fix sphcast/inlet", "dx", "fine"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 0", ["Fix sphcast/inlet", "velocity 0"]),
    (f"{FIX} 1 dx 0.001 {DISC} flow -1e-5", ["Fix sphcast/inlet", "flow -1e-5"]),
    (f"{FIX} 1 dx 0.001 shape disc 0 0 0 0 0 -1 0 velocity 1", ["Fix sphcast/inlet", "size 0"]),
    (f"{FIX} 1 dx 0.001 shape rect 0 0 0 0 0 -1 0.004 -0.002 velocity 1",
     ["Fix sphcast/inlet", "size -0.002"]),
    (f"{FIX} 1 dx 0.001 shape disc 0 0 0 0 0 0 0.004 velocity 1",
     ["Fix sphcast/inlet", "normal 0 0 0", "zero"]),
    (f"{FIX} 1 dx 0.001 shape rect 0 0 0 1 0 -1 0.004 0.004 velocity 1",
     ["Fix sphcast/inlet", "rect", "box axis", "1 0 -1"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 1 flow 1e-5",
     ["Fix sphcast/inlet", "velocity", "flow", "exclude"]),
    (f"{FIX} 1 dx 0.001 {DISC}", ["Fix sphcast/inlet", "velocity V or flow Q"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 1 temperature 900",
     ["Fix sphcast/inlet", "unknown keyword", "temperature"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity", ["Fix sphcast/inlet", "velocity", "needs a value"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 1 until/volume 0",
     ["Fix sphcast/inlet", "until/volume 0"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 1 until/time -2", ["Fix sphcast/inlet", "until/time -2"]),
    (f"{FIX} 1 dx 0.001 {DISC} velocity 1 rho 0", ["Fix sphcast/inlet", "rho 0"]),
    (f"{FIX} 1 dx 0.001 shape disc 0 0 0.01 0 0 -1 0.004 velocity 1",
     ["Fix sphcast/inlet", "inlet outside the box", "CZ = 0.01"]),
    (f"{FIX} 2 dx 0.001 {DISC} velocity 1", ["Fix sphcast/inlet", "atom type 2", "1-1"]),
    (f"{FIX} 0 dx 0.001 {DISC} velocity 1", ["Fix sphcast/inlet", "atom type 0"]),
    (f"{FIX} one dx 0.001 {DISC} velocity 1", ["Fix sphcast/inlet", "atom type one"]),
    (f"{FIX} 1 spacing 0.001 {DISC} velocity 1", ["Fix sphcast/inlet", "expected dx", "spacing"]),
    (f"{FIX} 1 dx 0.001 form disc 0 0 0 0 0 -1 0.008 velocity 1",
     ["Fix sphcast/inlet", "expected shape", "form"]),
    (f"{FIX} 1 dx 0.001 shape disc 0 0 0 0 0 -1 0.0005 velocity 1",
     ["Fix sphcast/inlet", "diameter 0.0005", "no lattice point"]),
]


@pytest.mark.parametrize("cmd,words", ERROR_CASES, ids=[c[0][len(FIX) + 1:] for c in ERROR_CASES])
def test_inlet_errors(cmd, words):
    expect_error(SETUP + [cmd], words)


def test_inlet_needs_pair_sphcast():
    setup = BOX + ["pair_style zero 0.002", "pair_coeff * *", "group metal type 1",
                   f"{FIX} 1 dx 0.001 {DISC} velocity 1", "run 0"]
    expect_error(setup, ["Fix sphcast/inlet", "pair_style sphcast", "rho"])


def test_inlet_needs_atom_style_sph():
    expect_error(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                  "create_box 1 box", f"fix in all sphcast/inlet 1 dx 0.1 {DISC} velocity 1"],
                 ["Fix sphcast/inlet", "atom_style sph"])


def test_blocked_patch_holds_the_pour():
    """Metal resting in front of the patch (a full sprue): no layer is created, the time held
    grows, and the injected count stays exact; once the metal is moved away the pour resumes
    at the patch."""
    setup = SETUP[:-1] + [
        # a resting block of the fluid's own type right below the rectangle patch
        "region plug block -0.003 0.003 -0.002 0.002 -0.004 -0.0004 units box",
        f"lattice sc {DX} origin 0.5 0.5 0.5", "create_atoms 1 region plug",
        f"set type 1 sph/rho {RHO0}", "group metal type 1",
        "fix int metal sphcast/integrate",
    ]
    l = lmp()
    for c in setup:
        l.command(c)
    nplug = l.get_natoms()
    assert nplug > 0
    for c in [f"fix in metal sphcast/inlet 1 dx {DX} {RECT} velocity 0.5", "run 200"]:
        l.command(c)
    held = l.extract_fix("in", 0, 1, 4)
    assert l.extract_fix("in", 0, 1, 0) == 0           # nothing injected
    assert l.get_natoms() == nplug
    assert held == pytest.approx(200 * DT - DX / 0.5, abs=2 * DT)   # from the first due layer on
    # move the plug out of the way: layers come again, from the patch on
    l.command("group plug region plug")
    l.command("displace_atoms plug move 0 0 -0.02 units box")
    l.command("run 100")
    count = l.extract_fix("in", 0, 1, 0)
    assert count > 0 and count % 24 == 0
    x, v, ids, vec = state(l)
    new = x[x[:, 2] > -0.01]
    assert new[:, 2].max() <= 1e-12 and new[:, 2].min() >= -100 * DT * 0.5 - DX
    assert l.extract_fix("in", 0, 1, 4) == pytest.approx(held, rel=1e-12)   # no more hold
    l.close()


ZB = -0.002                                   # the patch 2 mm below the box top: room upstream
RECTB = f"shape rect 0 0 {ZB} 0 0 -1 0.006 0.004"


def test_buffer_layers_upstream_then_join():
    """buffer 3: three layers wait upstream of the patch (not in the fix group, moving at V);
    they join the group as they cross the patch, so the injected count and volume follow the
    same schedule as without a buffer, and a particle that enters has its upstream kernel."""
    steps = 400
    l0 = inlet_run(RECTB, "velocity 0.5", steps)
    _, _, _, vec0 = state(l0)
    l0.close()
    l = inlet_run(RECTB, "velocity 0.5", steps, extra="buffer 3")
    x, v, ids, vec = state(l)
    # the same injected count, volume and mass as without a buffer
    assert vec[:4] == vec0[:4]
    n = l.get_natoms()
    assert n == vec[0] + 3 * 24                        # plus exactly three buffer layers
    l.command("group notmetal subtract all metal")
    l.command("variable nb equal count(notmetal)")
    assert l.extract_variable("nb") == 72              # the buffer is not in the fix group
    # buffer particles: upstream (z > 0 for inflow along -z), dx apart, moving at V
    up = x[:, 2] > ZB + 1e-12
    assert up.sum() == 72
    levels = np.unique(np.round(x[up, 2], 10))
    assert len(levels) == 3 and np.allclose(np.diff(levels), DX, rtol=1e-9)
    assert levels[-1] <= ZB + 3 * DX + 1e-12
    assert np.allclose(v[up], [0.0, 0.0, -0.5])
    # no overlap anywhere: the nearest neighbour is about dx or more
    d, _ = cKDTree(x).query(x, k=2)
    assert d[:, 1].min() > 0.9 * DX
    l.close()


def test_buffer_error():
    expect_error(SETUP + [f"fix in metal sphcast/inlet 1 dx {DX} {RECT} velocity 0.5 buffer 11"],
                 ["sphcast/inlet", "buffer", "11"])
    expect_error(SETUP + [f"fix in metal sphcast/inlet 1 dx {DX} {RECT} velocity 0.5 buffer x"],
                 ["sphcast/inlet", "buffer", "x"])
    # the buffer lives outside the fix group until it crosses the patch: group all cannot do
    expect_error(SETUP + [f"fix in all sphcast/inlet 1 dx {DX} {RECT} velocity 0.5 buffer 2"],
                 ["Fix sphcast/inlet", "buffer 2", "other than all"])


# ---------------------------------------------------------------- rate from a variable
def test_variable_rate_equal_to_a_constant_gives_the_same_pour():
    """`flow v_q` with a variable that is constant pours what `flow Q` pours: the same
    particles at the same places (to rounding: the variable schedule adds up the distance
    step by step, the constant one multiplies by the time)."""
    q, steps = 2.0e-5, 1000
    a = inlet_run(DISC, f"flow {q}", steps)
    b = lmp()
    for c in SETUP + [f"variable q equal {q}", f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow v_q",
                      f"run {steps}"]:
        b.command(c)
    assert a.get_natoms() == b.get_natoms() > 0
    xa, va, _, veca = state(a)
    xb, vb, _, vecb = state(b)
    assert veca == vecb
    assert np.allclose(xa[np.lexsort(xa.T)], xb[np.lexsort(xb.T)], rtol=0, atol=1e-12)
    assert np.allclose(va, vb, rtol=1e-12, atol=0)
    assert b.extract_fix("in", 0, 1, 5) == pytest.approx(q, rel=1e-12)    # f_in[6]: Q now
    a.close()
    b.close()


@pytest.mark.parametrize("buffer", [0, 1])
def test_variable_rate_ramp_injects_the_integral(buffer):
    """A pour rate falling linearly, Q(t) = Q0 (1 - t/T) (`flow v_q` with `variable q equal
    Q0*(1-time/T)`, a falling head): the injected volume is the integral Q0 (t - t^2/2T)
    within one layer, plus the one step by which the rate lags (it is evaluated at the end
    of each step for the next); the layers stay dx apart along n, and f_in[6] is the rate now.
    With a buffer the same holds for the layers that crossed the patch. (A rising rate would
    send faster layers into slower ones: a compression no fluid at rest survives.)"""
    q0, tq, steps = 3.0e-5, 0.05, 1000
    l = lmp()
    for c in SETUP + [f"variable q equal {q0}*(1.0-time/{tq})",
                      f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow v_q buffer {buffer}",
                      f"run {steps}"]:
        l.command(c)
    t = l.get_thermo("time")
    vol = l.extract_fix("in", 0, 1, 1)
    vlayer = 52 * DX**3
    exact = q0 * (t - t * t / (2 * tq))
    lag = q0 / tq * t * DT          # |dQ/dt| t dt
    assert exact - vlayer - lag <= vol <= exact + lag
    assert vol > 10 * vlayer
    assert l.extract_fix("in", 0, 1, 5) == pytest.approx(q0 * (1 - t / tq), rel=1e-9)
    assert l.extract_fix("in", 0, 1, 0) == 52 * l.extract_fix("in", 0, 1, 3)
    n = l.get_natoms()
    assert n == 52 * (l.extract_fix("in", 0, 1, 3) + buffer)
    l.close()


def test_variable_rate_negative_holds_and_resumes():
    """A rate variable below zero is taken as 0: nothing enters while it is; the pour goes on
    when it turns positive again (a ladle tipped back and forth)."""
    v0 = 0.4
    l = lmp()
    for c in SETUP + [f"variable v equal {v0}*(time<0.004)-1.0*(time>=0.004)*(time<0.008)+{v0}*(time>=0.008)",
                      f"fix in metal sphcast/inlet 1 dx {DX} {DISC} velocity v_v"]:
        l.command(c)
    steps = lambda t: int(round(t / DT))
    l.command(f"run {steps(0.004)}")
    n1 = l.get_natoms()
    assert n1 == 52 * int(np.floor(v0 * 0.004 / DX + 1e-9))    # 1 layer at 0.4 m/s in 4 ms
    l.command(f"run {steps(0.004)}")
    assert l.get_natoms() == n1
    assert l.extract_fix("in", 0, 1, 5) == 0.0
    l.command(f"run {steps(0.006)}")
    assert l.get_natoms() > n1
    l.close()


def test_variable_rate_restart_continues(tmp_path):
    """500 steps, write_restart, read_restart, 500 steps with `flow v_q` (a falling rate) gives
    the pour of 1000 straight steps: the distance travelled and the last rate are in the file."""
    def deck(l):
        for c in ["variable q equal 3.0e-5*(1.0-time/0.05)",
                  f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow v_q"]:
            l.command(c)

    straight = lmp()
    for c in SETUP:
        straight.command(c)
    deck(straight)
    straight.command("run 1000")
    rfile = tmp_path / "var.restart"
    first = lmp()
    for c in SETUP:
        first.command(c)
    deck(first)
    first.command("run 500")
    first.command(f"write_restart {rfile}")
    first.close()
    l = lmp()
    for c in [f"read_restart {rfile}", "pair_style sphcast kernel wendland viscosity none diffusion none",
              f"pair_coeff 1 1 {RHO0} {C0} 0.0 {H!r}", f"neighbor {0.3 * DX!r} bin",
              "neigh_modify every 1 delay 0 check yes", "fix int metal sphcast/integrate"]:
        l.command(c)
    deck(l)
    l.command("run 500")
    assert straight.get_natoms() > 5 * 52
    assert l.get_natoms() == straight.get_natoms()
    assert l.extract_fix("in", 0, 1, 3) == straight.extract_fix("in", 0, 1, 3)
    xa, xb = state(l)[0], state(straight)[0]
    sa, sb = np.lexsort(np.round(xa, 9).T), np.lexsort(np.round(xb, 9).T)
    assert np.allclose(xa[sa], xb[sb], rtol=0, atol=1e-12)
    l.close()
    straight.close()


@pytest.mark.parametrize("var,words", [
    ("", ["Fix sphcast/inlet", "qq", "does not exist"]),
    ("variable qq atom 1.0", ["Fix sphcast/inlet", "qq", "not equal-style"]),
], ids=["missing", "atom-style"])
def test_variable_rate_errors(var, words):
    expect_error(SETUP + ([var] if var else []) +
                 [f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow v_qq", "run 1"], words)


def test_variable_rate_until_time_with_buffer_stops():
    """`flow v_q until/time T buffer 2`: after T nothing more enters, and the buffer's layers
    (not integrated, moved by the fix) stand still upstream of the patch instead of moving on
    at the last rate through the fluid; f_in[6] reads 0."""
    t_end = 0.005
    l = lmp()
    for c in SETUP[:5] + ["region box block -0.006 0.006 -0.006 0.006 -0.04 0.004",
                          "create_box 1 box"] + SETUP[7:] + [
            "variable q equal 2.0e-5",
            f"fix in metal sphcast/inlet 1 dx {DX} {DISC} flow v_q until/time {t_end} buffer 2",
            f"run {int(round(t_end / DT)) + 20}"]:
        l.command(c)
    n_in = l.extract_fix("in", 0, 1, 0)
    assert n_in > 0 and l.extract_fix("in", 0, 1, 5) == 0.0
    l.command("variable nb equal count(in_buffer)")
    l.command("compute zb in_buffer reduce min z")
    l.command("run 0")
    nb = l.extract_variable("nb", None, 0)
    zb = l.extract_compute("zb", 0, 0)
    l.command("run 300")
    assert l.extract_fix("in", 0, 1, 0) == n_in
    assert l.extract_variable("nb", None, 0) == nb == 2 * 52
    assert l.extract_compute("zb", 0, 0) == zb >= 0.0       # still upstream (+z) of the patch
    l.close()
