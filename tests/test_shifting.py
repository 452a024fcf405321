"""Fickian particle shifting, `fix sphcast/integrate ... shift A` (issue 5), on its two proofs:

- Taylor-Green at t = 2 (the issue's time): the error of the vortex is reduced, not just
  at t = 1 (test_taylor_green.py). 50 x 50, the shipped setup (Wendland, h = 1.5 dx,
  pb = 0, CFL 0.25), A = 6 against no shifting.
- The free surface is not diffused: the Martin & Moyce dam break at a/dx = 20 with shift 6.
  Shifting moves particles down the gradient of their concentration, which at a free surface
  points out of the fluid; without the free-surface treatment (only the tangential part of
  the shift is kept where div r < 1.5 in 2D) the surface particles are pushed off the
  fluid, up to 0.1 h a step. Checked: no particle ends up more than 1.5 dx from its nearest
  neighbour (spray), the front and the residual column height stay where the run without
  shifting has them, and no particle gets past the wall.

Mutation check (session 8): with the free-surface treatment removed from
FixSPHCastIntegrate::shift_positions the dam-break test fails (numbers in
docs/fix_sphcast_integrate.md, "Particle shifting")."""

from __future__ import annotations

import pytest

from sphcast.cases import dambreak, taylor_green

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
    # measured: -0.93 without, -0.15 with (session 8)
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
