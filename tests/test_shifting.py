"""Fickian particle shifting, `fix sphcast/integrate ... shift A`, on its two proofs:

- Taylor-Green at t = 2: the error of the vortex is reduced, not just
  at t = 1 (test_taylor_green.py). 50 x 50, the shipped setup (Wendland, h = 1.5 dx,
  pb = 0, CFL 0.25), A = 6 against no shifting.
- The free surface is not diffused: the Martin & Moyce dam break at a/dx = 20 with shift 6.
  Shifting moves particles down the gradient of their concentration, which at a free surface
  points out of the fluid; without the free-surface treatment (only the tangential part of
  the shift is kept where div r < 1.5 in 2D) the surface particles are pushed off the
  fluid, up to 0.1 h a step. Checked: no particle ends up more than 1.5 dx from its nearest
  neighbour (spray), the front and the residual column height stay where the run without
  shifting has them, and no particle gets past the wall.

Mutation check: with the free-surface treatment removed from
FixSPHCastIntegrate::shift_positions the dam-break test fails (numbers in
docs/fix_sphcast_integrate.md, "Particle shifting")."""

from __future__ import annotations

import pytest

from sphcast.verify.cases import dambreak, taylor_green

TG = dict(kernel="wendland", hfac=1.5, pb=0.0)


def test_shifting_lowers_the_taylor_green_error_at_t2(record_property):
    plain = taylor_green("sphcast", N=50, tend=2.0, shiftA=0, **TG)
    shifted = taylor_green("sphcast", N=50, tend=2.0, shiftA=6, **TG)
    for k in ("vmax_err", "amp_err"):
        record_property(f"plain_{k}", plain[k])
        record_property(f"shift_{k}", shifted[k])
    print(f"\nTaylor-Green 50 x 50, t = {shifted['t']:.3f}: amplitude error {plain['amp_err']:+.3f} "
          f"without shifting, {shifted['amp_err']:+.3f} with shift 6 (peak speed "
          f"{plain['vmax_err']:+.3f} / {shifted['vmax_err']:+.3f})")
    assert plain["t"] >= 2.0 and shifted["t"] >= 2.0
    # measured: -0.93 without, -0.15 with
    assert abs(shifted["amp_err"]) < 0.25
    assert abs(shifted["amp_err"]) < 0.3 * abs(plain["amp_err"])
    assert abs(shifted["vmax_err"]) < 0.3 * abs(plain["vmax_err"])


@pytest.fixture(scope="module")
def dambreaks():
    return {A: dambreak(20, shift=A) for A in (0, 6)}


def test_shifting_keeps_the_free_surface_of_the_dam_break(dambreaks, record_property):
    plain, shifted = dambreaks[0], dambreaks[6]
    for k in ("mean_rel_err", "max_rel_err", "height_mean_rel_err", "isolated"):
        record_property(f"plain_{k}", plain[k])
        record_property(f"shift_{k}", shifted[k])
    print(f"\ndam break a/dx = 20: front error mean {plain['mean_rel_err']:.4f} -> "
          f"{shifted['mean_rel_err']:.4f}, max {plain['max_rel_err']:.4f} -> "
          f"{shifted['max_rel_err']:.4f}, residual height {plain['height_mean_rel_err']:.4f} -> "
          f"{shifted['height_mean_rel_err']:.4f}, isolated particles {plain['isolated']:.4f} -> "
          f"{shifted['isolated']:.4f} (without -> with shift 6)")
    # no spray: every particle keeps a neighbour within 1.5 dx (measured: none isolated)
    assert shifted["isolated"] == 0.0
    assert shifted["penetrated"] == 0
    # the surge and the column are where the run without shifting has them
    # (measured: front 0.61 -> 0.83 % mean, 1.68 -> 2.04 % max; height 4.3 -> 5.3 %)
    assert shifted["mean_rel_err"] < plain["mean_rel_err"] + 0.01
    assert shifted["max_rel_err"] < plain["max_rel_err"] + 0.015
    assert abs(shifted["height_mean_rel_err"] - plain["height_mean_rel_err"]) < 0.03


def _inlet_deck(prefill: bool):
    """A small 3D box, water poured by fix sphcast/inlet into the group `metal`, shift 6.
    With prefill, one particle of the group exists before the run (spacing known at init)."""
    dx, h = 0.001, 0.0013
    cmds = [
        "units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
        "region box block -0.006 0.006 -0.006 0.006 -0.03 0.002", "create_box 1 box",
        f"mass 1 {1000.0 * dx**3!r}",
        "pair_style sphcast kernel wendland viscosity none diffusion none",
        f"pair_coeff 1 1 1000.0 10.0 0.0 {h!r}",
        f"neighbor {0.3 * dx!r} bin", "neigh_modify every 1 delay 0 check yes",
        f"timestep {0.25 * h / 10.0!r}",
    ]
    if prefill:
        cmds += ["create_atoms 1 single 0 0 -0.025 units box", "set group all sph/rho 1000.0"]
    cmds += ["group metal type 1"]
    cmds += ["fix int metal sphcast/integrate shift 6",
             f"fix in metal sphcast/inlet 1 dx {dx} shape rect 0 0 0 0 0 -1 0.004 0.004 velocity 0.5"]
    return cmds, dx


@pytest.mark.parametrize("prefill", [False, True], ids=["empty-at-init", "particles-at-init"])
def test_shifting_spacing_of_a_group_filled_by_an_inlet(prefill):
    """The anti-clumping weight's spacing (f_int[4]) is the group's particle spacing dx even
    when the group is empty at init, as with an inlet-filled fluid: it is found at the first
    step with particles, not left at the fallback h/2 = 0.65 dx for the whole run (the jet
    of the stability suite)."""
    from conftest import lmp

    cmds, dx = _inlet_deck(prefill)
    l = lmp()
    for c in cmds:
        l.command(c)
    l.command("run 0")
    at0 = l.extract_fix("int", 0, 1, 3)
    if prefill:
        assert at0 == pytest.approx(dx, rel=1e-12)
    else:
        assert l.get_natoms() == 0
        assert at0 == pytest.approx(0.5 * 0.0013, rel=1e-12)    # nothing to shift yet
    l.command("run 150")                                          # 2.4 layers
    assert l.get_natoms() >= 2 * 16                                    # the inlet has poured
    assert l.extract_fix("int", 0, 1, 3) == pytest.approx(dx, rel=1e-12)
    # a new run re-finds it at init, from the particles now in the group
    l.command("run 1")
    assert l.extract_fix("int", 0, 1, 3) == pytest.approx(dx, rel=1e-12)
    l.close()
