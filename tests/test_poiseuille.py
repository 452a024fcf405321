"""Poiseuille flow start-up (Morris, Fox & Zhu 1997) at N = 20 particles across: the Adami
no-slip wall follows the series solution through the start-up and at steady state; a
free-slip wall gives the plug flow u = F t exactly; the batch metric scores the exact
profile as zero error. docs/validation.md has N = 20-80 and the stock walls."""

from __future__ import annotations

import numpy as np
import pytest

from sphcast.verify.cases import POIS_F, POIS_L, POIS_UMAX, poiseuille, poiseuille_exact, poiseuille_metrics


@pytest.mark.parametrize("tend,tol", [(0.0225, 0.005), (0.1125, 0.01), (1.0, 0.02)])
def test_adami_no_slip_follows_the_series_solution(tend, tol):
    # measured: RMS 0.0014, 0.0041, 0.0107 of u_max at these times
    r = poiseuille(20, tend, "sphcast")
    assert r["t"] == pytest.approx(tend, abs=1e-3)
    assert r["rms_u"] < tol, r
    assert r["max_u"] < 2 * tol, r
    assert r["u_centre"] == pytest.approx(r["u_centre_exact"], rel=0.02)
    assert r["vy"] < 1e-3           # the flow stays parallel to the walls


def test_free_slip_wall_gives_plug_flow():
    """Without wall friction nothing resists the body force: every particle moves at F t."""
    r = poiseuille(20, 0.1, "sphcast", slip="free")
    plug = POIS_F * r["t"]
    np.testing.assert_allclose(r["u"], plug, rtol=0.01)
    assert r["rms_u"] > 0.3          # and that is far from the Poiseuille profile


def test_metric_of_the_exact_profile_is_zero():
    y = (np.arange(20) + 0.5) * POIS_L / 20
    x = np.column_stack([np.zeros(20), y, np.zeros(20)])
    for t in (0.01, 0.1, 10.0):
        v = np.column_stack([poiseuille_exact(y, t), np.zeros(20), np.zeros(20)])
        m = poiseuille_metrics(x, v, t)
        assert m["rms_u"] < 1e-12 and m["max_u"] < 1e-12
    # the series at t = 0 is the fluid at rest, and at late times the parabola
    assert np.abs(poiseuille_exact(y, 0.0)).max() < 1e-3 * POIS_UMAX
    np.testing.assert_allclose(poiseuille_exact(np.array([POIS_L / 2]), 50.0), POIS_UMAX,
                               rtol=1e-9)


def test_shipped_sweep_scores_poiseuille():
    from conftest import ROOT
    from sphcast.sweep.batch import load_sweep

    name, _, cases = load_sweep(ROOT / "inputs" / "sweeps" / "poiseuille.toml")
    assert name == "poiseuille" and len(cases) == 27
    assert {c.metric for c in cases} == {"poiseuille"}
