"""fix sphcast/wall: hydrostatic tanks (2D, 3D), normals, MPI, the paper and Adami models."""

import numpy as np
import pytest

from conftest import INPUTS, lmp, read_dump_sorted, run_lmp_cli
from sphcast.verify.cases import hydrostatic

HYDRO = INPUTS / "hydrostatic" / "in.hydrostatic"


@pytest.mark.parametrize("model", ["adami", "paper"])
def test_hydrostatic_2d_pressure_and_containment(model, record_property):
    """Adami's tank at dx = H/45, cubic kernel, h = 1.2 dx, to t = 3 (ramp over t < 1):
    RMS pressure error below 2 % of rho0 g H, no fluid inside the walls."""
    r = hydrostatic(model, dim=2, ndx=45, tend=3.0)
    record_property("rms_p", r["rms_p"])
    record_property("vmax", r["vmax"])
    print(f"\nhydrostatic 2D {model}: rms p {r['rms_p']:.4f}, vmax {r['vmax']:.4f}, {r['wall_s']:.0f} s")
    assert r["rms_p"] < 0.02
    assert r["inside"] == 0
    if model == "adami":
        assert r["vmax"] < 0.01


@pytest.mark.xfail(strict=True, reason="the paper's normal-only wall force leaves the fluid "
                   "beside vertical walls without the wall's share of the vertical pressure "
                   "gradient: it keeps sliding along the wall at ~2 % of sqrt(gH) "
                   "(docs/validation.md)")
def test_hydrostatic_2d_paper_model_comes_to_rest():
    r = hydrostatic("paper", dim=2, ndx=45, tend=3.0)
    assert r["vmax"] < 0.01


def test_one_sided_continuity_ratchets_the_density():
    """The literal one-sided reading of eq. 6 (continuity only while approaching) pumps the
    density up at a wall at rest: why 'continuity normal' is the default of model paper."""
    ok = hydrostatic("paper", dim=2, ndx=30, tend=2.0)
    assert ok["rms_p"] < 0.02
    try:
        r = hydrostatic("paper", dim=2, ndx=30, tend=2.0, cont="approach")
    except Exception as e:    # the pumped-up wall layer blows particles out of the tank
        assert "Lost atoms" in str(e)
        return
    assert r["rms_p"] > 3 * ok["rms_p"]


@pytest.mark.parametrize("dim", [2, 3])
def test_normals_auto_point_into_the_cavity(dim):
    """Auto normals (f_wall[1..3]) of the tank walls equal the unit vector from each wall
    particle to the nearest cavity site (0 < x < 2, y > 0): into the fluid side, diagonal at
    the corners."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    ndx = 15 if dim == 2 else 8
    l = lmp({"ndx": ndx, "steps": 1, "dim": dim})
    l.file(str(HYDRO))
    nloc = l.extract_global("nlocal")
    xs = np.array(l.numpy.extract_atom("x")[:nloc])
    typ = np.array(l.numpy.extract_atom("type")[:nloc])
    nrm = np.array(l.numpy.extract_fix("wall", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:nloc])
    l.close()
    dx = 0.9 / ndx
    w = typ == 2
    xb = xs[w]
    near = xb.copy()
    last = (np.ceil(2.0 / dx - 0.5) - 0.5) * dx    # last lattice site inside 0 < x < 2
    near[:, 0] = np.clip(xb[:, 0], 0.5 * dx, last)
    near[:, 1] = np.maximum(xb[:, 1], 0.5 * dx)
    geo = near - xb
    geo /= np.linalg.norm(geo, axis=1)[:, None]
    assert w.sum() > 100
    assert np.allclose(nrm[w], geo, atol=1e-9)
    assert np.allclose(np.linalg.norm(nrm[w], axis=1), 1.0)


def test_mpi_walls_two_ranks_match_one(tmp_path):
    """Hydrostatic tank with walls, 100 steps on 1 and 2 ranks: positions within 1e-9 of the
    tank size, forces within 1e-8 of their largest value."""
    common = dict(ndx=15, steps=100, model="adami")
    run_lmp_cli(HYDRO, dict(common, out="one_dump"), nprocs=1, cwd=tmp_path)
    run_lmp_cli(HYDRO, dict(common, out="two_dump"), nprocs=2, cwd=tmp_path)
    a, b = read_dump_sorted(tmp_path / "one_dump"), read_dump_sorted(tmp_path / "two_dump")
    for k in ("x", "y"):
        assert np.abs(a[k] - b[k]).max() < 1e-9 * 2.0
    fa = np.abs(a["fy"]).max()
    assert np.abs(a["fy"] - b["fy"]).max() < 1e-8 * fa


def test_hydrostatic_3d_small_tank(record_property):
    """3D tank, dx = H/15, periodic depth of 6 spacings, cubic h = 1.3 dx (the 3D cubic
    spline's lattice gradient normalisation is 0.982 at 1.2 dx, 0.993 at 1.3 dx), Adami wall."""
    r = hydrostatic("adami", dim=3, ndx=15, tend=4.0, kernel="cubic", hfac=1.3)
    record_property("rms_p", r["rms_p"])
    record_property("vmax", r["vmax"])
    assert r["rms_p"] < 0.02
    assert r["vmax"] < 0.01
    assert r["inside"] == 0


@pytest.mark.xfail(strict=True, reason="paper wall in 3D: rms p 6 %, max speed 15 % of "
                   "sqrt(gH) at dx = H/15 (normal-only wall force, docs/validation.md)")
def test_hydrostatic_3d_paper_model():
    r = hydrostatic("paper", dim=3, ndx=15, tend=4.0, kernel="cubic", hfac=1.3)
    assert r["rms_p"] < 0.02 and r["vmax"] < 0.01
