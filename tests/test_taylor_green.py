"""2D Taylor-Green vortex at 100 x 100 (Re = 100): sphcast against exp(bt) and against stock.

sphcast setup (documented in docs/validation.md): Wendland kernel, h = 1.5 dx, pb = 0,
CFL step 0.25, Fickian shifting A = 6. Stock: sph/taitwater/morris + fix sph, Lucy support 4 dx
(its better setting). Both errors are recorded in the test report (record_property) and
printed.
"""

import pytest

from sphcast.verify.cases import taylor_green

SPHCAST = dict(kernel="wendland", hfac=1.5, pb=0.0, shiftA=6)


@pytest.fixture(scope="module")
def stock():
    return taylor_green("stock", N=100, sfac=4.0)


def test_taylor_green_peak_speed_within_10_percent(stock, record_property):
    ours = taylor_green("sphcast", N=100, **SPHCAST)
    for k in ("vmax_err", "amp_err", "wall_s"):
        record_property(f"sphcast_{k}", ours[k])
        record_property(f"stock_{k}", stock[k])
    print(f"\nTaylor-Green t={ours['t']:.3f}: sphcast peak-speed error {ours['vmax_err']:+.3f} "
          f"(amplitude {ours['amp_err']:+.3f}, {ours['wall_s']:.0f} s); stock "
          f"{stock['vmax_err']:+.3f} (amplitude {stock['amp_err']:+.3f}, {stock['wall_s']:.0f} s)")
    assert ours["t"] >= 1.0
    assert abs(ours["vmax_err"]) < 0.10
    assert abs(ours["amp_err"]) < 0.10
    # far better than stock on the same scene
    assert abs(ours["vmax_err"]) < 0.5 * abs(stock["vmax_err"])


def test_without_shifting_the_vortex_decays_too_fast():
    """The base model alone (no shifting) loses the vortex to particle disorder: the test
    documents why the shipped setup uses shifting (coarse 50 x 50 to stay cheap)."""
    plain = taylor_green("sphcast", N=50, kernel="wendland", hfac=1.5, pb=0.0)
    shifted = taylor_green("sphcast", N=50, **SPHCAST)
    assert plain["vmax_err"] < -0.3
    assert abs(shifted["vmax_err"]) < 0.15
