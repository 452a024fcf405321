"""What a deck leaves out: pair sphcast's default scheme is the validated one (Molteni density
diffusion 0.1 unless `diffusion none`), and a kernel/h pair whose gradient is off on the
particles' lattice by more than 1 % is warned about with what to use instead."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import gather, lmp


def block(pair: str, dim: int = 2, hfac: float = 1.2, log: str = "none", kgc: str = "no"):
    """A periodic block of 8^dim particles at dx = 1 mm with a density wave and random
    velocities; returns (forces, drho) of the setup force call, and the LAMMPS log text."""
    dx = 1e-3
    n = 8
    l = lmp(log=log)
    zlo, zhi = (0, n * dx) if dim == 3 else (-dx / 2, dx / 2)
    for c in ["units si", f"dimension {dim}", "atom_style sph", "boundary p p p",
              "atom_modify map array",
              f"region box block 0 {n * dx} 0 {n * dx} {zlo} {zhi} units box",
              "create_box 1 box",
              f"lattice {'sc' if dim == 3 else 'sq'} {dx} origin 0.5 0.5 {0.5 if dim == 3 else 0}",
              "create_atoms 1 box", f"mass 1 {1000 * dx ** dim}",
              "set group all sph/rho 1000",
              "variable r atom 1000*(1+0.01*sin(2*PI*x/0.008))",
              "set group all sph/rho v_r",
              "velocity all create 1e-3 4928 dist gaussian",
              pair + (" kgc yes" if kgc == "yes" else ""),
              f"pair_coeff * * 1000 10 1e-3 {hfac * dx}",
              f"neighbor {0.3 * dx} bin",
              "fix int all sphcast/integrate", "timestep 1e-6", "run 0"]:
        l.command(c)
    n_atoms = l.get_natoms()
    f = gather(l, "f", 3)
    d = np.array(l.gather_atoms("drho", 1, 1), dtype=float)
    l.close()
    return f, d, n_atoms


def test_default_diffusion_is_molteni_0p1():
    """No diffusion keyword gives the same forces and drho, to the bit, as
    `diffusion molteni 0.1`, and another drho than `diffusion none` (the density wave)."""
    f0, d0, _ = block("pair_style sphcast kernel wendland")
    f1, d1, _ = block("pair_style sphcast kernel wendland diffusion molteni 0.1")
    f2, d2, _ = block("pair_style sphcast kernel wendland diffusion none")
    assert np.array_equal(f0, f1) and np.array_equal(d0, d1)
    assert np.array_equal(f0, f2)                        # diffusion acts on drho only
    assert np.abs(d0 - d2).max() > 1e-3 * np.abs(d2).max()


@pytest.mark.parametrize("kernel,dim,hfac,warns,value", [
    ("cubic", 3, 1.2, True, "-1.8 %"),       # the paper's plate: cubic at 1.2 dx in 3D
    ("wendland", 2, 1.2, True, "-3.6 %"),
    ("wendland", 3, 1.3, True, "-2.1 %"),
    ("wendland", 2, 1.5, False, None),       # the dam-break deck's setup
    ("wendland", 3, 1.5, False, None),
    ("cubic", 2, 1.2, False, None),          # the tank's: -0.9 %
    ("cubic", 3, 1.3, False, None),          # what the warning advises in 3D
    ("cubic", 2, 1.25, False, None),         # and in 2D
])
def test_gradient_normalisation_warning(tmp_path, kernel, dim, hfac, warns, value):
    log = tmp_path / "log.lammps"
    block(f"pair_style sphcast kernel {kernel}", dim=dim, hfac=hfac, log=str(log))
    text = log.read_text()
    w = [line for line in text.splitlines() if "gradient normalisation" in line]
    if not warns:
        assert not w, w
        return
    assert len(w) == 1, w                                       # once, not at every run
    assert w[0].startswith("WARNING: Pair style sphcast: kernel " + kernel)
    assert f"at h = {hfac:g} dx" in w[0] and value in w[0]
    better = {"wendland": "h = 1.5 dx keeps it within 0.3 %"}.get(
        kernel, "h = 1.3 dx keeps it within 0.7 %" if dim == 3 else "h = 1.25 dx keeps it within 0.1 %")
    assert better in w[0] and "kgc yes" in w[0]


def test_no_warning_with_kgc(tmp_path):
    """kgc yes makes the gradient exact on linear fields: no warning."""
    log = tmp_path / "log.lammps"
    block("pair_style sphcast kernel wendland", dim=2, hfac=1.2, log=str(log), kgc="yes")
    assert "gradient normalisation" not in log.read_text()
