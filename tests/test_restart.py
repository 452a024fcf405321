"""Nothing lost: a run split in two, or continued from write_restart / read_restart, gives
the same trajectory as one run (fix sphcast/integrate stores the force-time predictors)."""

import numpy as np
import pytest

from conftest import DECKS, INPUTS, expect_error, gather, lmp

DECK = DECKS / "in.random_block"
TAIL = [  # what a deck re-specifies after read_restart (pair styles carry no restart info)
    "pair_style sphcast kernel wendland viscosity laminar diffusion none",
    "pair_coeff * * 1000.0 10.0 0.05 0.0013",
    "neighbor 0.0003 bin", "neigh_modify every 1 delay 0 check yes",
]


def state(l):
    return [gather(l, "x", 3), gather(l, "v", 3), gather(l, "rho", 1)]


def close(a, b, tol=1e-12):
    for p, q in zip(a, b):
        assert np.abs(p - q).max() <= tol * max(np.abs(p).max(), 1e-30)


@pytest.mark.parametrize("adaptive", [False, True])
def test_split_run_equals_one_run(adaptive):
    fix = "fix int all sphcast/integrate" + (" dt/cfl 0.25" if adaptive else "")
    runs = []
    for split in ([200], [100, 100]):
        l = lmp({"dim": 2, "n": 14})
        l.file(str(DECK))
        l.command("unfix int")
        l.command(fix)
        for n in split:
            l.command(f"run {n}")
        runs.append(state(l) + [np.array([l.get_thermo("time")])])
        l.close()
    close(runs[0], runs[1])


def test_restart_continues_exactly(tmp_path):
    fix = "fix int all sphcast/integrate dt/cfl 0.25"
    l = lmp({"dim": 2, "n": 14})
    l.file(str(DECK))
    l.command("unfix int")
    l.command(fix)
    l.command("run 200")
    ref = state(l) + [np.array([l.get_thermo("time")])]
    l.close()

    rf = str(tmp_path / "half.restart")
    l = lmp({"dim": 2, "n": 14})
    l.file(str(DECK))
    l.command("unfix int")
    l.command(fix)
    l.command("run 100")
    l.command(f"write_restart {rf}")
    l.close()

    l = lmp()
    l.command(f"read_restart {rf}")
    for c in TAIL + [fix]:
        l.command(c)
    l.command("run 100")
    got = state(l) + [np.array([l.get_thermo("time")])]
    l.close()
    close(ref, got)


def test_restart_with_walls_continues_exactly(tmp_path):
    """Hydrostatic tank with fix sphcast/wall: 40 steps straight vs 20 + restart + 20."""
    deck = INPUTS / "hydrostatic" / "in.hydrostatic"
    v = {"ndx": 12, "steps": 40, "model": "adami"}
    l = lmp(v)
    l.file(str(deck))
    ref = state(l)
    l.close()

    rf = str(tmp_path / "tank.restart")
    l = lmp(dict(v, steps=20))
    l.file(str(deck))
    l.command(f"write_restart {rf}")
    l.close()
    dx = 0.9 / 12
    l = lmp()
    l.command(f"read_restart {rf}")
    # the deck passes c0 and h through ${...}, i.e. printed with %.15g: the same values here
    c0, h = f"{10 * 0.9 ** 0.5:.15g}", f"{1.2 * dx:.15g}"
    for c in ["pair_style sphcast kernel cubic diffusion none", f"pair_coeff * * 1.0 {c0} 0.01 {h}",
              f"neighbor {0.3 * dx} bin", "neigh_modify every 1 delay 0 check yes exclude group wall wall",
              "variable gmag equal \"(time<1.0)*0.5*(sin((time-0.5)*PI)+1.0) + (time>=1.0)\"",
              "fix grav water gravity v_gmag vector 0 -1 0",
              "fix int water sphcast/integrate dt/cfl 0.25",
              "fix wall wall sphcast/wall water model adami", "run 20"]:
        l.command(c)
    got = state(l)
    l.close()
    close(ref, got, tol=1e-11)


# ------------------------------------------------------------------ every fix, 200 = 100 + 100
def full_state(l):
    """x, v, rho and (the leap-frog's force-time input) f, by atom ID."""
    return [gather(l, "x", 3), gather(l, "v", 3), gather(l, "rho", 1), gather(l, "f", 3)]


def tank_tail(model):
    """What the tank deck re-specifies after read_restart (pair and fixes), the deck's values
    printed as it prints them (%.15g)."""
    dx = 0.9 / 12
    c0, h = f"{10 * 0.9 ** 0.5:.15g}", f"{1.2 * dx:.15g}"
    return ["pair_style sphcast kernel cubic diffusion none", f"pair_coeff * * 1.0 {c0} 0.01 {h}",
            f"neighbor {0.3 * dx} bin",
            "neigh_modify every 1 delay 0 check yes exclude group wall wall",
            "variable gmag equal \"(time<1.0)*0.5*(sin((time-0.5)*PI)+1.0) + (time>=1.0)\"",
            "fix grav water gravity v_gmag vector 0 -1 0",
            "fix int water sphcast/integrate dt/cfl 0.25",
            f"fix wall wall sphcast/wall water model {model}"]


@pytest.mark.parametrize("model", ["paper", "adami"])
def test_restart_with_walls_200_steps(tmp_path, model):
    """fix sphcast/integrate (adaptive step) + fix sphcast/wall (auto normals, P_b, the g of
    the last force call): 200 steps straight and 100 + restart + 100 agree to 1e-12."""
    deck = INPUTS / "hydrostatic" / "in.hydrostatic"
    v = {"ndx": 12, "steps": 200, "model": model}
    l = lmp(v)
    l.file(str(deck))
    ref = full_state(l) + [np.array([l.get_thermo("time")])]
    l.close()

    rf = str(tmp_path / "tank.restart")
    l = lmp(dict(v, steps=100))
    l.file(str(deck))
    l.command(f"write_restart {rf}")
    l.close()
    l = lmp()
    l.command(f"read_restart {rf}")
    for c in tank_tail(model) + ["run 100"]:
        l.command(c)
    got = full_state(l) + [np.array([l.get_thermo("time")])]
    l.close()
    assert np.abs(ref[1]).max() > 1e-4    # the water moved (gravity ramps up from zero)
    close(ref, got)


def test_restart_with_inlet_200_steps(tmp_path):
    """fix sphcast/inlet (schedule origin, layer and particle counters, injected mass) with
    fix sphcast/integrate: 200 steps straight and 100 + restart + 100 give the same atom
    count, and positions, velocities, densities (by atom ID) and counters to 1e-12."""
    dx, h, c0 = 0.001, 0.0013, 10.0
    setup = [
        "units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
        "region box block -0.006 0.006 -0.006 0.006 -0.04 0.002", "create_box 1 box",
        f"mass 1 {1000.0 * dx**3!r}"]
    tail = ["pair_style sphcast kernel wendland diffusion none", f"pair_coeff 1 1 1000.0 {c0} 1e-3 {h!r}",
            f"neighbor {0.3 * dx!r} bin", "neigh_modify every 1 delay 0 check yes",
            "fix grav metal gravity 9.81 vector 0 0 -1",
            "fix int metal sphcast/integrate dt/cfl 0.25",
            f"fix in metal sphcast/inlet 1 dx {dx} shape disc 0 0 0 0 0 -1 0.008 velocity 0.4"]
    first = setup + [f"timestep {0.25 * h / c0!r}", "group metal type 1"] + tail

    def counters(l):
        return np.array([l.extract_fix("in", 0, 1, i) for i in range(4)])

    l = lmp()
    for c in first + ["run 200"]:
        l.command(c)
    ref = full_state(l) + [counters(l), np.array([l.get_thermo("time")])]
    l.close()

    rf = str(tmp_path / "inlet.restart")
    l = lmp()
    for c in first + ["run 100", f"write_restart {rf}"]:
        l.command(c)
    n100 = l.get_natoms()
    l.close()
    l = lmp()
    l.command(f"read_restart {rf}")
    for c in tail + ["run 100"]:
        l.command(c)
    got = full_state(l) + [counters(l), np.array([l.get_thermo("time")])]
    l.close()
    assert 0 < n100 < len(ref[0])    # layers entered before and after the restart
    assert len(got[0]) == len(ref[0])
    close(ref, got)


def _inlet_buffer_deck(dx=0.001, h=0.0013, c0=10.0):
    setup = [
        "units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
        "region box block -0.006 0.006 -0.006 0.006 -0.04 0.006", "create_box 1 box",
        f"mass 1 {1000.0 * dx**3!r}"]
    tail = ["pair_style sphcast kernel wendland diffusion none", f"pair_coeff 1 1 1000.0 {c0} 1e-3 {h!r}",
            f"neighbor {0.3 * dx!r} bin", "neigh_modify every 1 delay 0 check yes",
            "fix grav metal gravity 9.81 vector 0 0 -1",
            "fix int metal sphcast/integrate dt/cfl 0.25",
            f"fix in metal sphcast/inlet 1 dx {dx} shape disc 0 0 0 0 0 -1 0.004 velocity 0.4 "
            "buffer 2"]
    return setup + [f"timestep {0.25 * h / c0!r}", "group metal type 1"] + tail, tail


def test_restart_mid_pour_with_buffer(tmp_path):
    """A restart in the middle of a pour through an inlet with a buffer (particles that exist
    ahead of schedule, outside the fix group, until they cross the patch) continues exactly:
    200 steps straight against 100 + restart + 100, to 1e-12. The groups come back with the
    restart file; a deck that redoes 'group metal type 1' after read_restart would put the
    buffer into the integrated group: that is an ERROR naming fix sphcast/inlet and the buffer
    group, not NaN densities (before the check it stopped with 'atom ... has density -nan')."""
    first, tail = _inlet_buffer_deck()
    l = lmp()
    for c in first + ["run 200"]:
        l.command(c)
    ref = full_state(l) + [np.array([l.get_thermo("time")])]
    nref = l.get_natoms()
    l.close()

    rf = str(tmp_path / "buffer.restart")
    l = lmp()
    for c in first + ["run 100", f"write_restart {rf}"]:
        l.command(c)
    l.command("variable nbuf equal count(in_buffer)")
    nbuf = l.extract_variable("nbuf", None, 0)
    l.close()
    assert nbuf > 0    # the buffer exists at the restart

    l = lmp()
    l.command(f"read_restart {rf}")
    for c in tail + ["run 100"]:
        l.command(c)
    got = full_state(l) + [np.array([l.get_thermo("time")])]
    l.close()
    assert len(got[0]) == nref
    close(ref, got)

    expect_error([f"read_restart {rf}", "group metal type 1"] + tail + ["run 10"],
                 ["Fix sphcast/inlet", "in_buffer", "group metal", "read_restart"])


def test_atoms_created_between_runs_continue_from_their_density():
    """An atom created between two runs (create_atoms) has no force-time density of the
    last step: the continued run's setup uses its rho (fix sphcast/integrate marks it at
    creation) instead of whatever its slot held, and the forces stay finite."""
    l = lmp()
    for c in ["units si", "dimension 3", "atom_style sph", "boundary f f f",
              "atom_modify map array", "region box block -0.01 0.01 -0.01 0.01 -0.01 0.01",
              "create_box 1 box", "lattice sc 0.001", "region blk block -0.003 0.003 -0.003 "
              "0.003 -0.003 0.003 units box", "create_atoms 1 region blk", "mass 1 1e-6",
              "set group all sph/rho 1000", "pair_style sphcast kernel wendland diffusion none",
              "pair_coeff 1 1 1000.0 10.0 1e-3 0.0013", "neighbor 0.0003 bin",
              "fix int all sphcast/integrate", "timestep 2e-5", "run 20",
              "create_atoms 1 single 0.0045 0 0 units box", "set atom 344 sph/rho 1003",
              "run 0"]:
        l.command(c)
    rho, f = gather(l, "rho", 1), gather(l, "f", 3)
    l.close()
    # the setup forces were computed with its own density (1003), not with its slot's old
    # content (zero, which stops pair sphcast with 'density 0', or a departed atom's value)
    assert len(rho) == 344 and rho[-1] == 1003.0
    assert np.all(np.isfinite(f)) and np.abs(f[-1]).max() > 0.0
