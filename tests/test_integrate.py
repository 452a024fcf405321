"""fix sphcast/integrate: second-order leap-frog, the CFL step, the thermo vector, update->atime."""

import numpy as np
import pytest

from conftest import DECKS, gather, lmp

DECK = DECKS / "in.random_block"


def state_after(tend, dt, **vars):
    l = lmp(dict(dict(dim=2, n=12), **vars))
    l.file(str(DECK))
    l.command(f"timestep {dt}")
    l.command(f"run {int(round(tend / dt))}")
    x, v, rho = gather(l, "x", 3), gather(l, "v", 3), gather(l, "rho", 1)
    l.close()
    return x, v, rho


def test_leapfrog_is_second_order():
    """Halving dt cuts the error (against dt/8) by about 4 in x, v and rho."""
    dt0 = 1.0e-5
    tend = 40 * dt0
    ref = state_after(tend, dt0 / 8)
    errs = []
    for dt in (dt0, dt0 / 2):
        s = state_after(tend, dt)
        errs.append([np.abs(a - b).max() for a, b in zip(s, ref)])
    for k, name in enumerate(("x", "v", "rho")):
        ratio = errs[0][k] / errs[1][k]
        assert 3.0 < ratio < 5.5, f"{name}: error ratio {ratio:.2f} for halved dt"


def test_cfl_step_matches_formula_and_time_accumulates():
    l = lmp(dict(dim=2, n=12))
    l.file(str(DECK))
    l.command("unfix int")
    l.command("fix int all sphcast/integrate dt/cfl 0.3 dt/force 0.2 dt/visc 0.1")
    l.command("run 10")
    h, c0, mu, rho0 = 1.3e-3, 10.0, 0.05, 1000.0
    v = gather(l, "v", 3)
    f = gather(l, "f", 3)
    rho = gather(l, "rho", 1)
    m = rho0 * 1e-3**2
    vmag = np.sqrt((v**2).sum(1))
    a = np.sqrt((f**2).sum(1)) / m
    expect = min((0.3 * h / (c0 + vmag)).min(), (0.2 * np.sqrt(h / a)).min(),
                 (0.1 * rho * h * h / mu).min())
    dt = l.extract_global("dt")
    assert dt == pytest.approx(expect, rel=1e-12)
    assert l.extract_fix("int", 0, 1, 0) == pytest.approx(dt, rel=1e-15)
    assert l.extract_fix("int", 0, 1, 1) == pytest.approx(vmag.max(), rel=1e-12)
    assert l.extract_fix("int", 0, 1, 2) == pytest.approx(np.abs(rho / rho0 - 1).max(), rel=1e-12)
    # the simulated time is the sum of the steps taken (update->atime kept right)
    t_before = l.get_thermo("time")
    dts = []
    for _ in range(5):
        dts.append(l.extract_global("dt"))
        l.command("run 1")
    assert l.get_thermo("time") == pytest.approx(t_before + sum(dts), rel=1e-12)
    assert len(set(dts)) > 1    # the step really changed from step to step
    l.close()


def test_dt_max_clamps():
    l = lmp(dict(dim=2, n=12))
    l.file(str(DECK))
    l.command("unfix int")
    l.command("fix int all sphcast/integrate dt/cfl 0.3 dt/max 1e-7")
    l.command("run 3")
    assert l.extract_global("dt") == 1e-7
    l.close()


def test_unintegrated_group_stays_put():
    """Particles outside the fix group are not moved (the base for wall particles)."""
    l = lmp(dict(dim=2, n=12))
    l.file(str(DECK))
    l.command("unfix int")
    l.command("region left block INF 0.006 INF INF INF INF units box")
    l.command("group left region left")
    x0 = gather(l, "x", 3)
    l.command("fix int left sphcast/integrate")
    l.command("run 20")
    x1 = gather(l, "x", 3)
    inside = x0[:, 0] < 0.006
    assert np.array_equal(x0[~inside], x1[~inside])
    assert np.abs(x0[inside] - x1[inside]).max() > 0
    l.close()
