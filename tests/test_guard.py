"""fix sphcast/wall guard: a particle fired at a wall of dummy particles (Adami model).

A lone fluid particle at 20 or 40 m/s (c0 = 10 m/s) goes through the Adami wall: without the
guard it ends up past the plane of the first wall layer's centres (20 m/s) or leaves the box
(40 m/s); with `guard yes` it never goes past that plane (checked every step), nothing is
lost, and f_wallbc[1] counts the corrections. At 2 m/s it bounces off the wall long before
the plane, the guard never acts and the trajectory is the same to the last bit. Fired into
the concave corner of the floor and the right wall, it stays out of both with `guard/corners
yes` (the rule for concave corners), and gets in with the plain guard.
"""

from __future__ import annotations

import math

import pytest

from conftest import expect_error, lmp

DX = 0.01


def _scene(guard: str, V: float, nfl: int = 1, at: tuple | None = None, vx: float = 0.0):
    """The floor, a left and a right wall (x > 0.07: a concave corner with the floor), and a
    row of nfl fluid particles at y = 0.02 fired down at V; or one particle at `at` fired
    at (vx, -V)."""
    drop = (f"create_atoms 1 single {at[0]} {at[1]} 0 units box" if at else
            f"region drop block 0 {nfl * DX} 0.02 {0.02 + DX} INF INF units box\n"
            "create_atoms 1 region drop")
    l = lmp()
    for c in f"""
units si
dimension 2
atom_style sph
boundary f f p
region box block -0.11 0.11 -0.05 0.2 -0.005 0.005 units box
create_box 2 box
lattice sq {DX} origin 0.5 0.5 0
region floor block -0.1 0.1 -0.03 0 INF INF units box
create_atoms 2 region floor
region left block -0.1 -0.07 0 0.1 INF INF units box
create_atoms 2 region left
region right block 0.07 0.1 0 0.1 INF INF units box
create_atoms 2 region right
{drop}
mass * {1000 * DX * DX}
set group all sph/rho 1000
group water type 1
group wall type 2
velocity water set {vx} {-V} 0 units box
pair_style sphcast kernel cubic diffusion none
pair_coeff * * 1000 10 0.001 {1.2 * DX}
neighbor {0.5 * DX} bin
neigh_modify every 1 delay 0 check yes exclude group wall wall
fix int water sphcast/integrate dt/cfl 0.25
fix wallbc wall sphcast/wall water model adami guard {guard}
timestep 1e-4
thermo_modify lost ignore
variable nw equal count(water)
variable ymin equal bound(water,ymin)
variable xmax equal bound(water,xmax)
""".strip().splitlines():
        l.command(c)
    return l


def _fire(guard: str, V: float, nfl: int = 1, steps: int = 100):
    """Lowest fluid position over the run (in dx above the wall face y = 0; -inf once a
    particle is lost), the corrections counted, the final positions."""
    l = _scene(guard, V, nfl)
    low = math.inf
    for _ in range(steps):
        l.command("run 1 pre no post no")
        n = l.extract_variable("nw")
        low = min(low, l.extract_variable("ymin") / DX if n == nfl else -math.inf)
    count = l.numpy.extract_fix("wallbc", 0, 1, 0)
    y = l.extract_variable("ymin")
    l.close()
    return low, count, y


@pytest.mark.parametrize("V", [20.0, 40.0])
def test_guard_keeps_a_fast_particle_out_of_the_wall(V):
    low_off, _, _ = _fire("no", V)
    assert low_off < -0.5, f"without the guard the particle stayed above {low_off:.3f} dx"
    low_on, count, _ = _fire("yes", V)
    assert low_on >= -0.5 - 1e-9, f"guarded particle reached {low_on:.3f} dx (plane: -0.5)"
    assert count >= 1


def test_guard_plane_fraction():
    """guard 0.25: the plane a quarter spacing above the first layer's centres."""
    low, count, _ = _fire("0.25", 20.0)
    assert count >= 1
    assert low >= -0.25 - 1e-9


def test_guard_is_inert_when_nothing_reaches_the_wall():
    low_off, _, y_off = _fire("no", 2.0)
    low_on, count, y_on = _fire("yes", 2.0)
    assert low_off > 0.5    # bounced well before the plane
    assert count == 0
    assert y_on == y_off


# shots into the corner of the floor and the right wall that go past the first layer's
# plane with the plain guard (0.34, 0.61 dx; 0.31 and lost), which lets a particle beside
# the corner's diagonal-normal wall particle off (it faces two ways, as at a convex edge):
# the four of 48 shots tried (x0 0.040-0.058, vx 8-30, vy 14-30 m/s) with the largest
# excursions
@pytest.mark.parametrize("x0,vx,V", [(0.047, 20.0, 14.0), (0.058, 14.0, 30.0),
                                     (0.053, 20.0, 14.0), (0.047, 30.0, 20.0)])
def test_guard_holds_a_concave_corner(x0, vx, V):
    """A particle fired at 14-36 m/s into the corner of the floor (wall face y = 0, first
    layer's centres y = -0.5 dx) and the right wall (x = 0.07, centres 0.075): with `guard
    yes guard/corners yes` it never gets past either plane (checked every step until it has
    bounced back to y > 0.04) and is not lost; without the guard, and with the plain guard,
    it goes in."""
    def worst(guard):
        l = _scene(guard, V, at=(x0, 0.025), vx=vx)
        w = -math.inf
        for _ in range(150):
            l.command("run 1 pre no post no")
            if l.extract_variable("nw") < 1:
                w = math.inf
                break
            if l.extract_variable("ymin") > 0.04:
                break
            w = max(w, (-0.005 - l.extract_variable("ymin")) / DX,
                    (l.extract_variable("xmax") - 0.075) / DX)
        l.close()
        return w
    assert worst("no") > 0.1
    assert worst("yes") > 0.1      # the plain guard: spared by the corner's diagonal normal
    w = worst("yes guard/corners yes")
    assert w <= 1e-9, f"guarded particle {w:.3f} dx past a plane of the corner"


@pytest.mark.parametrize("words,expect", [
    ("guard no guard/corners yes", ["sphcast/wall", "guard/corners yes needs guard"]),
    ("guard yes guard/corners maybe", ["sphcast/wall", "guard/corners", "maybe"])])
def test_guard_corners_errors(words, expect):
    expect_error(["units si", "dimension 2", "atom_style sph",
                  "region box block 0 1 0 1 -0.1 0.1", "create_box 2 box",
                  "pair_style sphcast kernel cubic diffusion none", "pair_coeff * * 1000 10 0.001 0.1",
                  "group water type 1", "group wall type 2",
                  f"fix w wall sphcast/wall water {words}"], expect)


@pytest.mark.parametrize("word", ["maybe", "0.7", "-0.1"])
def test_guard_bad_value(word):
    expect_error(["units si", "dimension 2", "atom_style sph",
                  "region box block 0 1 0 1 -0.1 0.1", "create_box 2 box",
                  "pair_style sphcast kernel cubic diffusion none", "pair_coeff * * 1000 10 0.001 0.1",
                  "group water type 1", "group wall type 2",
                  f"fix w wall sphcast/wall water guard {word}"],
                 ["sphcast/wall", "guard", word])


@pytest.mark.parametrize("extra", [{"xhi": 0.116, "xoff": -0.003},
                                   {"xhi": 0.246, "xoff": 0.043, "vx": 12, "corners": "yes"}],
                         ids=["floor", "corner"])
def test_guard_one_and_two_ranks_agree(tmp_path, extra):
    """On a 2 x 1 grid cut at x = 0.003, the drop (shifted 0.3 dx off the wall columns) has
    particles on one rank whose nearest floor particle is the other rank's, and those pairs
    are held by the wall's rank (newton half list: the floor is below): they reach the
    fluid's owner by the reverse communication. The same corrections and the same positions
    and velocities after 100 steps on 1 and on 2 ranks. (Without that communication the
    velocities differ by 11 m/s; checked.) "corner": the drop fired at (12, -20) m/s into the
    corner of the floor and the right wall, the cut at x = 0.068 beside it (18 corrections,
    13 with the plain guard), with guard/corners yes."""
    import numpy as np

    from conftest import DECKS, read_dump_sorted, run_lmp_cli

    res = {}
    for n in (1, 2):
        p = run_lmp_cli(DECKS / "guard_fire.lmp", {"procs": f"{n} 1 1", "out": f"f{n}.dump",
                                                   **extra},
                        nprocs=n, cwd=tmp_path, timeout=120)
        count = int(float(next(s for s in p.stdout.splitlines()
                               if s.startswith("guard corrections")).split()[-1]))
        res[n] = count, read_dump_sorted(tmp_path / f"f{n}.dump")
    assert res[1][0] >= 1 and res[1][0] == res[2][0], (res[1][0], res[2][0])
    for c in ("x", "y", "vx", "vy"):
        assert np.allclose(res[1][1][c], res[2][1][c], rtol=0, atol=1e-9), c
