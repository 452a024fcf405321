"""Momentum conservation, newton on/off and 1 vs 2 MPI ranks give the same forces."""

import numpy as np
import pytest

from conftest import DECKS, gather, lmp, read_dump_sorted, run_lmp_cli

DECK = DECKS / "in.random_block"


def forces(**vars):
    l = lmp(vars)
    l.file(str(DECK))
    f = gather(l, "f", 3)
    drho = gather(l, "drho", 1)
    l.close()
    return f, drho


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ["cubic", "wendland"])
def test_total_force_zero(dim, kernel):
    f, drho = forces(dim=dim, kernel=kernel, n=14 if dim == 2 else 8)
    scale = np.abs(f).sum(0).max()
    assert scale > 0
    assert np.all(np.abs(f.sum(0)) < 1e-12 * scale)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("visc", ["laminar", "none"])
def test_newton_on_off_identical(dim, visc):
    n = 14 if dim == 2 else 8
    f_on, d_on = forces(dim=dim, newton="on", visc=visc, n=n)
    f_off, d_off = forces(dim=dim, newton="off", visc=visc, n=n)
    assert np.abs(f_on - f_off).max() <= 1e-12 * np.abs(f_on).max()
    assert np.abs(d_on - d_off).max() <= 1e-12 * np.abs(d_on).max()


def test_viscosity_keyword_changes_forces():
    f_lam, _ = forces(dim=2, visc="laminar", n=14)
    f_none, _ = forces(dim=2, visc="none", n=14)
    assert np.abs(f_lam - f_none).max() > 1e-3 * np.abs(f_lam).max()


@pytest.mark.parametrize("procs", ["2 1 1", "1 2 1"])
def test_mpi_two_ranks_match_one(tmp_path, procs):
    """Step-0 forces identical (1e-12) and 200-step trajectories within 1e-8 on 1 and 2 ranks."""
    common = dict(dim=3, n=10, steps=200)
    run_lmp_cli(DECK, dict(common, out="one"), nprocs=1, cwd=tmp_path)
    run_lmp_cli(DECK, dict(common, out="two", procs=procs), nprocs=2, cwd=tmp_path)
    a0, b0 = read_dump_sorted(tmp_path / "one.f0"), read_dump_sorted(tmp_path / "two.f0")
    for k in ("x", "y", "z"):    # the same particle behind each ID on both runs
        assert np.array_equal(a0[k], b0[k])
    fa = np.column_stack([a0[k] for k in ("fx", "fy", "fz")])
    fb = np.column_stack([b0[k] for k in ("fx", "fy", "fz")])
    assert np.abs(fa - fb).max() <= 1e-12 * np.abs(fa).max()
    a, b = read_dump_sorted(tmp_path / "one.run"), read_dump_sorted(tmp_path / "two.run")
    L = 10 * 0.001
    for k in ("x", "y", "z"):
        d = np.abs(a[k] - b[k])
        d = np.minimum(d, L - d)    # periodic images
        assert d.max() < 1e-8 * L
    for k in ("vx", "vy", "vz"):
        assert np.abs(a[k] - b[k]).max() < 1e-8 * np.abs(a[k]).max()
    # the run moved the particles: the comparison is not of two static states
    assert np.abs(a["x"] - a0["x"]).max() > 1e-3 * 0.001
