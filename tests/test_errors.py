"""Every argument error of pair sphcast and fix sphcast/integrate is a LAMMPS ERROR that names
the command and the offending word (one test per message)."""

import pytest

from conftest import expect_error

BOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 2 box",
    "lattice sq 0.001 origin 0.5 0.5 0", "create_atoms 1 box", "mass * 1.0e-3",
    "set group all sph/rho 1000.0",
]
PAIR = BOX + ["pair_style sphcast kernel wendland", "pair_coeff * * 1000 10 1e-3 0.0012"]

PAIR_STYLE_CASES = [
    ("pair_style sphcast", ["pair_style sphcast", "missing"]),
    ("pair_style sphcast kernel", ["pair_style sphcast", "missing"]),
    ("pair_style sphcast kernel quintic", ["Pair style sphcast", "quintic"]),
    ("pair_style sphcast kernel cubic viscosity artificial", ["Pair style sphcast", "artificial"]),
    ("pair_style sphcast kernel cubic gamma 0.5", ["Pair style sphcast", "gamma", "0.5"]),
    ("pair_style sphcast kernel cubic gamma seven", ["Pair style sphcast", "gamma", "seven"]),
    ("pair_style sphcast kernel cubic pb -1", ["Pair style sphcast", "pb", "-1"]),
    ("pair_style sphcast kernel cubic pb x1", ["Pair style sphcast", "pb", "x1"]),
    ("pair_style sphcast kernel cubic shifting 1", ["Pair style sphcast", "unknown keyword", "shifting"]),
    ("pair_style sphcast kernel cubic pb", ["Pair style sphcast", "pb", "needs a value"]),
    ("pair_style sphcast viscosity none gamma 7", ["Pair style sphcast", "kernel", "required"]),
    ("pair_style sphcast kernel cubic diffusion", ["Pair style sphcast", "diffusion", "needs a value"]),
    ("pair_style sphcast kernel cubic diffusion molteni", ["Pair style sphcast", "molteni", "DELTA"]),
    ("pair_style sphcast kernel cubic diffusion molteni 2", ["Pair style sphcast", "molteni 2"]),
    ("pair_style sphcast kernel cubic diffusion molteni tiny", ["Pair style sphcast", "tiny"]),
    ("pair_style sphcast kernel cubic diffusion fickian 0.1", ["Pair style sphcast", "diffusion fickian"]),
]


@pytest.mark.parametrize("cmd,words", PAIR_STYLE_CASES, ids=[c[0] for c in PAIR_STYLE_CASES])
def test_pair_style_errors(cmd, words):
    expect_error(BOX + [cmd], words)


PAIR_COEFF_CASES = [
    ("pair_coeff 1 1 1000 10 1e-3", ["pair_coeff (sphcast)", "missing"]),
    ("pair_coeff 1 1 1000 10 1e-3 0.0012 0.5", ["Pair_coeff sphcast", "extra", "0.5"]),
    ("pair_coeff 1 3 1000 10 1e-3 0.0012", ["Pair_coeff sphcast", "type 3"]),
    ("pair_coeff x 1 1000 10 1e-3 0.0012", ["Pair_coeff sphcast", "type x"]),
    ("pair_coeff 1 1 0 10 1e-3 0.0012", ["Pair_coeff sphcast", "rho0", " 0 "]),
    ("pair_coeff 1 1 water 10 1e-3 0.0012", ["Pair_coeff sphcast", "rho0", "water"]),
    ("pair_coeff 1 1 1000 -10 1e-3 0.0012", ["Pair_coeff sphcast", "c0", "-10"]),
    ("pair_coeff 1 1 1000 10 -1e-3 0.0012", ["Pair_coeff sphcast", "mu", "-1e-3"]),
    ("pair_coeff 1 1 1000 10 1e-3 0", ["Pair_coeff sphcast", "h", " 0 "]),
    ("pair_coeff 1 1 1000 10 1e-3 1.2mm", ["Pair_coeff sphcast", "h", "1.2mm"]),
]


@pytest.mark.parametrize("cmd,words", PAIR_COEFF_CASES, ids=[c[0] for c in PAIR_COEFF_CASES])
def test_pair_coeff_errors(cmd, words):
    expect_error(BOX + ["pair_style sphcast kernel cubic", cmd], words)


def test_pair_h_must_be_shared():
    expect_error(BOX + ["pair_style sphcast kernel cubic", "pair_coeff 1 1 1000 10 1e-3 0.0012",
                        "pair_coeff 2 2 1000 10 1e-3 0.0015", "pair_coeff 1 2 1000 10 1e-3 0.0012",
                        "fix int all sphcast/integrate", "run 0"],
                 ["Pair style sphcast", "one h", "0.0015"])


def test_pair_unset_cross_pair_with_different_h():
    expect_error(BOX + ["pair_style sphcast kernel cubic", "pair_coeff 1 1 1000 10 1e-3 0.0012",
                        "pair_coeff 2 2 1000 10 1e-3 0.0015", "run 0"],
                 ["Pair style sphcast", "h"])


def test_pair_missing_type_coeffs():
    """LAMMPS' own check lists the unset type pairs."""
    expect_error(BOX + ["pair_style sphcast kernel cubic", "pair_coeff 1 1 1000 10 1e-3 0.0012",
                        "run 0"], ["pair coeffs are not set", "2      2: is not set"])


def test_pair_needs_atom_style_sph():
    expect_error(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                  "create_box 1 box", "mass 1 1", "pair_style sphcast kernel cubic",
                  "pair_coeff * * 1000 10 1e-3 0.1", "run 0"],
                 ["Pair style sphcast", "atom_style sph"])


FIX_CASES = [
    ("fix int all sphcast/integrate dt/cfl", ["Fix sphcast/integrate", "dt/cfl", "needs a value"]),
    ("fix int all sphcast/integrate dt/cfl 2", ["Fix sphcast/integrate", "dt/cfl", "2"]),
    ("fix int all sphcast/integrate dt/cfl fast", ["Fix sphcast/integrate", "dt/cfl", "fast"]),
    ("fix int all sphcast/integrate dt/cfl 0.2 dt/force 0", ["Fix sphcast/integrate", "dt/force", "0"]),
    ("fix int all sphcast/integrate dt/cfl 0.2 dt/visc 1.5", ["Fix sphcast/integrate", "dt/visc", "1.5"]),
    ("fix int all sphcast/integrate dt/cfl 0.2 dt/max -1", ["Fix sphcast/integrate", "dt/max", "-1"]),
    ("fix int all sphcast/integrate dt/cfl 0.2 dt/min -1", ["Fix sphcast/integrate", "dt/min", "-1"]),
    ("fix int all sphcast/integrate dt/cfl 0.2 dt/min 1e-3 dt/max 1e-4",
     ["Fix sphcast/integrate", "dt/min", "dt/max"]),
    ("fix int all sphcast/integrate dt/max 1e-4", ["Fix sphcast/integrate", "dt/max", "dt/cfl"]),
    ("fix int all sphcast/integrate dt/force 0.2", ["Fix sphcast/integrate", "dt/force", "dt/cfl"]),
    ("fix int all sphcast/integrate shift 0", ["Fix sphcast/integrate", "shift", "0"]),
    ("fix int all sphcast/integrate xsph 0.5", ["Fix sphcast/integrate", "unknown keyword", "xsph"]),
]


@pytest.mark.parametrize("cmd,words", FIX_CASES, ids=[c[0] for c in FIX_CASES])
def test_fix_errors(cmd, words):
    expect_error(PAIR + [cmd], words)


def test_fix_needs_pair_sphcast():
    expect_error(BOX + ["pair_style zero 0.002", "pair_coeff * *", "fix int all sphcast/integrate",
                        "run 0"], ["Fix sphcast/integrate", "pair_style sphcast"])


def test_fix_needs_atom_style_sph():
    expect_error(["units si", "atom_style atomic", "region box block 0 1 0 1 0 1",
                  "create_box 1 box", "fix int all sphcast/integrate"],
                 ["Fix sphcast/integrate", "atom_style sph"])


def test_dt_min_stops_the_run_naming_particle_and_limit():
    """A step below dt/min stops the run; the message names the particle and the limit."""
    msg = expect_error(PAIR + ["velocity all set 0 0 0", "set atom 17 vx 500.0",
                               "fix int all sphcast/integrate dt/cfl 0.25 dt/min 1e-6", "run 5"],
                       ["Fix sphcast/integrate", "dt/min", "particle 17", "CFL"])
    assert "below" in msg


def test_zero_density_is_an_error_not_nan():
    expect_error(BOX[:-1] + ["pair_style sphcast kernel cubic", "pair_coeff * * 1000 10 1e-3 0.0012",
                             "fix int all sphcast/integrate", "run 0"],
                 ["Pair style sphcast", "density 0", "sph/rho"])


def test_unstable_run_says_so_not_set_rho():
    """A run whose density goes negative (here: two particles driven at each other far
    faster than the step allows) is told the run became unstable and to shorten the step, not
    to set rho0 (the message for a density never set)."""
    msg = expect_error(PAIR + ["fix int all sphcast/integrate", "timestep 1e-4",
                               "set atom 17 vx 300.0", "set atom 18 vx -300.0", "run 50"],
                       ["Pair style sphcast", "unstable", "smaller time step", "dt/cfl"])
    assert "set group" not in msg


def test_repeated_pair_style_resets_defaults():
    """A second pair_style line does not inherit keywords of the first (same forces as fresh)."""
    import numpy as np
    from conftest import gather, lmp

    def forces(first):
        l = lmp()
        for c in BOX + ["displace_atoms all random 0.0002 0.0002 0 77 units box"] + first + [
                "pair_style sphcast kernel cubic", "pair_coeff * * 1000 10 1e-3 0.0012",
                "set group all sph/rho 1003.0", "run 0"]:
            l.command(c)
        f = gather(l, "f", 3)
        l.close()
        return f

    fresh = forces([])
    again = forces(["pair_style sphcast kernel wendland pb 500 gamma 3 viscosity none"])
    assert np.abs(fresh).max() > 0
    assert np.array_equal(fresh, again)


# ---------------------------------------------------------------- fix sphcast/wall
WALLBOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p", "atom_modify map array",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 2 box",
    "lattice sq 0.001 origin 0.5 0.5 0", "region low block INF INF INF 0.003 INF INF units box",
    "create_atoms 1 box", "mass * 1.0e-3", "set region low type 2",
    "group fluid type 1", "group wall type 2", "set group all sph/rho 1000.0",
    "pair_style sphcast kernel cubic", "pair_coeff * * 1000 10 1e-3 0.0012",
    "neigh_modify exclude group wall wall", "fix int fluid sphcast/integrate",
]

WALL_CASES = [
    ("fix w wall sphcast/wall", ["fix sphcast/wall", "missing"]),
    ("fix w wall sphcast/wall water", ["Fix sphcast/wall", "fluid group water"]),
    ("fix w wall sphcast/wall wall", ["Fix sphcast/wall", "fluid group wall", "wall group"]),
    ("fix w wall sphcast/wall fluid model dbc", ["Fix sphcast/wall", "model dbc"]),
    ("fix w wall sphcast/wall fluid model", ["Fix sphcast/wall", "model", "needs"]),
    ("fix w wall sphcast/wall fluid model adami slip partial", ["Fix sphcast/wall", "slip partial"]),
    ("fix w wall sphcast/wall fluid slip no", ["Fix sphcast/wall", "slip no", "adami"]),
    ("fix w wall sphcast/wall fluid model adami continuity approach",
     ["Fix sphcast/wall", "continuity approach", "paper"]),
    ("fix w wall sphcast/wall fluid continuity half", ["Fix sphcast/wall", "continuity half"]),
    ("fix w wall sphcast/wall fluid velocity 1 0", ["Fix sphcast/wall", "velocity", "3 value"]),
    ("fix w wall sphcast/wall fluid velocity 1 0 fast", ["Fix sphcast/wall", "velocity", "fast"]),
    ("fix w wall sphcast/wall fluid friction 0.3", ["Fix sphcast/wall", "unknown keyword", "friction"]),
    ("fix w wall sphcast/wall fluid tension maybe", ["Fix sphcast/wall", "tension", "maybe"]),
    ("fix w wall sphcast/wall fluid tension", ["Fix sphcast/wall", "tension", "needs"]),
    ("fix w wall sphcast/wall fluid velocity 0 0 1", ["Fix sphcast/wall", "vz", "2D"]),
]


@pytest.mark.parametrize("cmd,words", WALL_CASES, ids=[c[0] for c in WALL_CASES])
def test_wall_errors(cmd, words):
    expect_error(WALLBOX + [cmd], words)


def test_wall_normals_name_missing():
    expect_error(WALLBOX + ["fix w wall sphcast/wall fluid normals nrm", "run 0"],
                 ["Fix sphcast/wall", "normals nrm", "property/atom d2_nrm 3"])


def test_wall_normals_name_zero():
    expect_error(WALLBOX + ["fix nrm all property/atom d2_nrm 3",
                            "fix w wall sphcast/wall fluid normals nrm", "run 0"],
                 ["Fix sphcast/wall", "normals nrm", "zero"])


def test_wall_empty_group():
    expect_error(WALLBOX + ["group none empty", "fix w none sphcast/wall fluid", "run 0"],
                 ["Fix sphcast/wall", "wall group none", "empty"])


def test_wall_needs_pair_sphcast():
    expect_error(WALLBOX[:-4] + ["pair_style zero 0.002", "pair_coeff * *",
                                 "fix w wall sphcast/wall fluid", "run 0"],
                 ["Fix sphcast/wall", "pair_style sphcast"])


def test_wall_must_not_be_integrated():
    expect_error(WALLBOX + ["fix int2 wall sphcast/integrate", "fix w wall sphcast/wall fluid",
                            "run 0"], ["Fix sphcast/wall", "overlaps", "int2"])


def test_wall_wall_pairs_must_be_excluded_when_walls_share_a_type():
    """Wall particles of a type that fluid particles also have: pair sphcast cannot leave
    their pairs out by type, so the list holds wall-wall pairs unless the deck excludes them."""
    box = [c for c in WALLBOX if not c.startswith("neigh_modify")]
    box = [c for c in box if c not in ("set region low type 2", "group fluid type 1",
                                       "group wall type 2")]
    i = box.index("set group all sph/rho 1000.0")
    box[i:i] = ["group wall region low", "group fluid subtract all wall"]
    expect_error(box + ["fix nrm all property/atom d2_nrm 3", "set group wall d2_nrm[2] 1.0",
                        "fix w wall sphcast/wall fluid normals nrm", "run 0"],
                 ["Fix sphcast/wall", "wall-wall", "neigh_modify exclude group wall wall"])


def _wall_run(exclude: bool, log: str = "none"):
    import numpy as np
    from conftest import lmp
    box = [c for c in WALLBOX if not c.startswith("neigh_modify")]
    if exclude:
        box.append("neigh_modify exclude group wall wall")
    l = lmp(log=log)
    for c in box + ["fix nrm all property/atom d2_nrm 3", "set group wall d2_nrm[2] 1.0",
                    "velocity fluid create 0.01 4928 dist uniform",
                    "fix w wall sphcast/wall fluid normals nrm", "thermo_style custom step",
                    "run 20"]:
        l.command(c)
    f = np.array(l.gather_atoms("f", 1, 3), dtype=float)
    l.close()
    return f


def test_wall_only_type_needs_no_exclude(tmp_path):
    """Wall particles with a type of their own: pair sphcast gives the wall-wall type pair a
    zero cutoff, so LAMMPS lists no wall-wall pair and the deck needs no 'neigh_modify
    exclude' (the wall fix's check for wall-wall pairs passes); the trajectory is the same
    to the bit as with the exclusion, and a deck that still has it is told it is redundant."""
    import numpy as np
    plain = _wall_run(False)
    log = tmp_path / "log.lammps"
    excl = _wall_run(True, str(log))
    assert np.abs(plain).max() > 0
    assert np.array_equal(plain, excl)
    text = log.read_text()
    assert "WARNING: Pair style sphcast: 'neigh_modify exclude' only removes wall-wall" in text
    assert text.count("only removes wall-wall") == 1


def test_inlet_with_a_wall_only_type():
    """An inlet that would pour particles of a type that holds only wall particles (their
    pairs with that type's walls have a zero cutoff) is refused."""
    box3 = ["units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
            "region box block 0 0.01 0 0.01 0 0.01 units box", "create_box 2 box",
            "lattice sc 0.001 origin 0.5 0.5 0.5",
            "region low block INF INF INF INF INF 0.003 units box",
            "region mid block INF INF INF INF 0.003 0.006 units box",
            "create_atoms 2 region low", "create_atoms 1 region mid", "mass * 1.0e-6",
            "group fluid type 1", "group wall type 2", "set group all sph/rho 1000.0",
            "pair_style sphcast kernel cubic", "pair_coeff * * 1000 10 1e-3 0.0012",
            "fix int fluid sphcast/integrate", "fix nrm all property/atom d2_nrm 3",
            "set group wall d2_nrm[3] 1.0", "fix w wall sphcast/wall fluid normals nrm"]
    expect_error(box3 + ["fix in fluid sphcast/inlet 2 dx 0.001 shape rect 0.005 0.005 0.009 "
                         "0 0 -1 0.004 0.004 velocity 0.1", "run 0"],
                 ["Fix sphcast/inlet", "type 2", "only wall particles", "fluid type"])


def test_wall_auto_normals_without_cavity():
    """A wall that fills its own bounding box has no cavity side: a clear error."""
    expect_error(WALLBOX + ["fix w wall sphcast/wall fluid", "run 0"],
                 ["Fix sphcast/wall", "normals auto", "no cavity side", "normals NAME"])


# ---------------------------------------------------------------- found by tests/test_fuzz.py
# Each of these crashed LAMMPS (an uncaught std::out_of_range from std::stod, std::stoi or
# utils::bounds aborts the process) or was silently accepted before the parser caught it.
INLET_SETUP = [
    "units si", "dimension 3", "atom_style sph", "boundary f f f",
    "region box block -0.006 0.006 -0.006 0.006 -0.04 0.002", "create_box 1 box",
    "mass 1 1e-6", "pair_style sphcast kernel wendland viscosity none",
    "pair_coeff 1 1 1000 10 0 0.0013", "group metal type 1",
]
INLET = "fix in metal sphcast/inlet"

BEYOND_DOUBLE_CASES = [  # one value beyond the range of a double per command
    (BOX, "pair_style sphcast kernel cubic pb 1e400", ["Pair style sphcast", "pb", "1e400"]),
    (BOX + ["pair_style sphcast kernel cubic"], "pair_coeff 1 1 1000 10 1e-3 -1e999",
     ["Pair_coeff sphcast", "h", "-1e999"]),
    (PAIR, "fix int all sphcast/integrate dt/cfl 0.25 dt/max 1e400",
     ["Fix sphcast/integrate", "dt/max", "1e400"]),
    (WALLBOX, "fix w wall sphcast/wall fluid velocity 1e400 0 0",
     ["Fix sphcast/wall", "velocity", "1e400"]),
    (INLET_SETUP, f"{INLET} 1 dx 1e400 shape disc 0 0 0 0 0 -1 0.008 velocity 1",
     ["Fix sphcast/inlet", "dx", "1e400"]),
]


@pytest.mark.parametrize("setup,cmd,words", BEYOND_DOUBLE_CASES,
                         ids=[c[1] for c in BEYOND_DOUBLE_CASES])
def test_value_beyond_double_range(setup, cmd, words):
    expect_error(setup + [cmd], words + ["beyond the range of a double"])


@pytest.mark.parametrize("types", ["1*99999999999999999999", "1*1*1", "*1*", "1**"])
def test_pair_coeff_bad_type_range(types):
    """utils::bounds threw on the first (abort) and read 1*1*1 as 1*1 (accepted)."""
    expect_error(BOX + ["pair_style sphcast kernel cubic", f"pair_coeff {types} 1 1000 10 1e-3 0.0012"],
                 ["Pair_coeff sphcast", f"atom type {types}", "1-2"])


def test_pair_coeff_b_beyond_double_range():
    """B = rho0 c0^2 / gamma overflowed to inf: every pressure inf or nan, without a word."""
    expect_error(BOX + ["pair_style sphcast kernel cubic", "pair_coeff * * 1000 1e200 1e-3 0.0012"],
                 ["Pair_coeff sphcast", "rho0 c0^2", "1000 x 1e200^2", "beyond the range"])


def test_inlet_type_beyond_int_range():
    expect_error(INLET_SETUP + [f"{INLET} 99999999999 dx 0.001 shape disc 0 0 0 0 0 -1 0.008 "
                                "velocity 1"],
                 ["Fix sphcast/inlet", "atom type 99999999999", "beyond the range of an int"])


@pytest.mark.parametrize("patch", ["shape disc 0 0 0 0 0 -1 0.008", "shape rect 0 0 0 0 0 -1 0.006 0.004"])
def test_inlet_patch_too_many_sites(patch):
    """dx far below the patch: an error, not an int overflow or a loop over 1e14 sites."""
    expect_error(INLET_SETUP + [f"{INLET} 1 dx 1e-9 {patch} velocity 1"],
                 ["Fix sphcast/inlet", "lattice sites of dx 1e-9", "at most 1e+07"])


@pytest.mark.parametrize("scale", ["1e200", "1e-200"])
def test_inlet_normal_of_huge_or_tiny_components(scale):
    """The normal's length overflowed (1e200: a zero normal, every layer stacked at the centre
    with zero velocity, accepted) or underflowed (1e-200: 'the zero vector')."""
    import numpy as np
    from conftest import gather, lmp

    l = lmp()
    for c in INLET_SETUP + ["neighbor 0.0003 bin", "timestep 3.25e-5",
                            "fix int metal sphcast/integrate",
                            f"{INLET} 1 dx 0.001 shape disc 0 0 0 {scale} 0 -{scale} 0.004 "
                            "velocity 40", "run 3"]:
        l.command(c)
    v = gather(l, "v", 3)
    l.close()
    assert len(v) > 0
    assert np.allclose(v, 40.0 * np.array([1.0, 0.0, -1.0]) / np.sqrt(2.0), rtol=1e-14, atol=0)


def test_reinit_needs_this_steps_pair_forces():
    """reinit's kernel sums come from pair sphcast's pass of the same step: with the pair
    switched off (pair_modify compute no) the fix stops with a clear message, not stale sums."""
    expect_error(PAIR + ["pair_modify compute no",
                         "fix int all sphcast/integrate reinit 0.02", "timestep 1e-5", "run 3"],
                 ["Fix sphcast/integrate", "reinit", "pair sphcast", "pair_modify compute no"])
