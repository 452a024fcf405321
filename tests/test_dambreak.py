"""2D Martin & Moyce dam break (n^2 = 2) at a/dx = 20: sphcast walls against the experiment
and against stock sph/taitwater + fix sph + fix sph/stationary on the same deck."""

import pytest

from sphcast.verify.cases import dambreak


@pytest.fixture(scope="module")
def stock():
    return dambreak(20, style="stock")


@pytest.mark.parametrize("wall", ["adami", "paper"])
def test_dambreak_front_and_containment(wall, stock, record_property):
    r = dambreak(20, wall=wall)
    for k in ("mean_rel_err", "max_rel_err", "wall_s", "penetrated", "height_mean_rel_err"):
        record_property(f"sphcast_{k}", r[k])
        record_property(f"stock_{k}", stock[k])
    print(f"\ndam break a/dx=20 {wall}: mean {r['mean_rel_err']:.3f} max {r['max_rel_err']:.3f} "
          f"({r['wall_s']:.1f} s, {r['penetrated']} inside); stock mean {stock['mean_rel_err']:.3f} "
          f"max {stock['max_rel_err']:.3f} ({stock['wall_s']:.1f} s)")
    assert r["n_points"] >= 10          # the front ran far enough to compare
    assert r["penetrated"] == 0
    assert r["mean_rel_err"] < stock["mean_rel_err"]
    # residual column height at the back wall against M&M Table 6 (about 10 points here)
    assert r["height_points"] >= 8
    assert r["height_mean_rel_err"] < 0.06
    if wall == "adami":
        assert r["mean_rel_err"] < 0.02
        assert r["max_rel_err"] < 0.04
    # model paper: only asked to beat stock here (docs/validation.md has its numbers)


def test_dambreak_3d_runs_stable_to_the_far_wall():
    """3D tank (a wide in z, walls on all sides), a/dx = 10, to just after the surge hits the
    far wall at Z = 5: no lost atoms (the deck stops on a loss), no fluid inside a wall,
    finite fields."""
    import numpy as np

    r = dambreak(10, dim=3, Tend=4.4)
    assert r["Z"].max() >= 4.95          # reached the far wall (x = 5a)
    assert r["penetrated"] == 0
    assert np.all(np.isfinite(r["Z"]))


def test_density_diffusion_damps_the_noise():
    """delta-SPH (diffusion molteni 0.1, the deck's default) against none at a/dx = 20: the
    largest density deviation over the run drops by more than 2x, the front stays right."""
    import re

    import sphcast

    def max_dev(diff, tmp):
        log = f"{tmp}/log.{diff.split()[0]}"
        l = sphcast.lammps(["-screen", "none", "-log", log, "-nocite", "-var", "ndx", "20",
                            "-var", "diff", diff, "-var", "out", f"{tmp}/f"])
        from sphcast.io import find_input as find_deck
        l.file(str(find_deck("dambreak/in.dambreak")))
        l.close()
        num = re.compile(r"^\s*-?[0-9.]+(e[-+]?[0-9]+)?$", re.I)
        rows = [w for w in (l.split() for l in open(log))
                if len(w) == 7 and all(num.match(x) for x in w)]    # thermo lines
        assert len(rows) > 5
        return max(float(r[6]) for r in rows)

    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        noisy, smooth = max_dev("none", tmp), max_dev("molteni 0.1", tmp)
    print(f"\nmax |rho/rho0-1|: none {noisy:.4f}, molteni 0.1 {smooth:.4f}")
    assert smooth < 0.5 * noisy
    r = dambreak(20, wall="adami", diff="molteni 0.1")
    assert r["mean_rel_err"] < 0.02 and r["penetrated"] == 0


def test_refine_scores_on_curves_with_known_answers():
    """sphcast.verify.refine's alternatives to M&M's clock (the reference README: 'align ... or
    compare the slope of Z(T)'): the experiment itself, late by 0.3 and sampled finely, has a
    best shift of -0.3 with no error left, and its slope error is zero; the same curve run 5 %
    faster (T / 1.05) has a slope error of +5 %, whatever the clock."""
    import numpy as np

    from sphcast.verify.cases import martin_moyce_front
    from sphcast.verify.refine import best_shift_errors, slope_error

    ref = martin_moyce_front()
    Z = np.linspace(1.0, 4.3, 400)
    T = np.interp(Z, ref[:, 1], ref[:, 0]) + 0.3
    b = best_shift_errors(T, Z, ref)
    # (the curve between the measured points is a linear interpolation: 1e-3 is its accuracy)
    assert abs(b["best_shift"] + 0.3) < 1e-3
    assert b["best_mean_rel_err"] < 1e-3
    assert abs(slope_error(T, Z, ref)["slope_rel_err"]) < 1e-3
    fast = slope_error(T / 1.05 + 0.7, Z, ref)
    assert abs(fast["slope_rel_err"] - 0.05) < 1e-3
