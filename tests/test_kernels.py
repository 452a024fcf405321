"""Kernels and EOS: the very header-only code the pair style compiles, through its C ABI."""

import ctypes
import itertools
from pathlib import Path

import numpy as np
import pytest

import sphcast

LIB = ctypes.CDLL(str(Path(sphcast.plugin_dir()) / "libsphcast_physics.so"))
LIB.sphcast_kernel.restype = ctypes.c_double
LIB.sphcast_kernel.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double]
for fn in (LIB.sphcast_tait_pressure, LIB.sphcast_tait_density):
    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.c_double] * 5

KINDS = {"cubic": 0, "wendland": 1}


def kern(kind, dim, deriv, r, h):
    f = np.vectorize(lambda x: LIB.sphcast_kernel(KINDS[kind], dim, deriv, float(x), h))
    return f(np.asarray(r, dtype=float))


def lattice(dim, reach):
    g = np.arange(-reach, reach + 1, dtype=float)
    return np.array(list(itertools.product(g, repeat=dim)))


@pytest.mark.parametrize("kind", ["cubic", "wendland"])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("hfac", [2.0, 2.5])
def test_normalisation_and_first_moment(kind, dim, hfac):
    """sum_j V W(x - x_j) = 1 and sum_j V (x_j - x) W = 0 at an off-lattice point, to 1e-3."""
    dx, h = 1.0, hfac
    pts = lattice(dim, int(np.ceil(2 * h)) + 1) * dx
    rng = np.random.default_rng(7)
    for _ in range(3):
        x0 = rng.uniform(-0.5, 0.5, dim) * dx
        d = pts - x0
        w = kern(kind, dim, 0, np.linalg.norm(d, axis=1), h)
        V = dx**dim
        assert abs((V * w).sum() - 1.0) < 1e-3
        assert np.all(np.abs(V * (d * w[:, None]).sum(0)) < 1e-3 * h)


@pytest.mark.parametrize("kind", ["cubic", "wendland"])
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_continuous_normalisation(kind, dim):
    """The radial integral of W over its support is 1 (to 1e-6), for each dimension."""
    h = 0.7
    r = np.linspace(0, 2 * h, 200001)
    w = kern(kind, dim, 0, r, h)
    shell = {1: 2.0 * np.ones_like(r), 2: 2 * np.pi * r, 3: 4 * np.pi * r**2}[dim]
    trap = getattr(np, "trapezoid", None) or np.trapz
    assert abs(trap(w * shell, r) - 1.0) < 1e-6
    assert kern(kind, dim, 0, [2 * h, 2.5 * h], h).max() == 0.0


@pytest.mark.parametrize("kind", ["cubic", "wendland"])
@pytest.mark.parametrize("dim", [2, 3])
def test_derivative_matches_finite_difference(kind, dim):
    h = 1.3
    r = np.linspace(0.05, 1.95 * h, 57)
    eps = 1e-6
    fd = (kern(kind, dim, 0, r + eps, h) - kern(kind, dim, 0, r - eps, h)) / (2 * eps)
    dw = kern(kind, dim, 1, r, h)
    assert np.allclose(dw, fd, rtol=1e-6, atol=1e-9 * abs(fd).max())
    assert np.all(dw <= 0.0)
    # the loop's F = (1/r) dW/dr, evaluated without a division for Wendland
    assert np.allclose(kern(kind, dim, 2, r, h), dw / r, rtol=1e-12)


@pytest.mark.parametrize("kind", ["cubic", "wendland"])
def test_gradient_antisymmetry(kind):
    """grad_i W_ij = x_ij F(r) matches the finite-difference gradient of W(|x_i - x_j|) with
    respect to x_i, and minus the one with respect to x_j (random pairs in 3D)."""
    rng = np.random.default_rng(3)
    h, eps = 1.0, 1e-6
    checked = 0
    for _ in range(60):
        xi, xj = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        r = np.linalg.norm(xi - xj)
        if not 0.05 < r < 1.95 * h:
            continue
        g = (xi - xj) * kern(kind, 3, 2, r, h)
        w = lambda a, b: float(kern(kind, 3, 0, np.linalg.norm(a - b), h))
        e = np.eye(3) * eps
        gi = np.array([(w(xi + e[k], xj) - w(xi - e[k], xj)) / (2 * eps) for k in range(3)])
        gj = np.array([(w(xi, xj + e[k]) - w(xi, xj - e[k])) / (2 * eps) for k in range(3)])
        assert np.allclose(g, gi, rtol=1e-5, atol=1e-8)
        assert np.allclose(g, -gj, rtol=1e-5, atol=1e-8)
        checked += 1
    assert checked > 20


def test_tait_round_trip_and_values():
    rho0, c0, gamma = 2371.0, 10.0, 7.0
    B = rho0 * c0**2 / gamma
    for rho in (0.98 * rho0, rho0, 1.013 * rho0):
        p = LIB.sphcast_tait_pressure(rho, rho0, c0, gamma, 0.0)
        assert p == pytest.approx(B * ((rho / rho0) ** 7 - 1.0), rel=1e-12, abs=1e-9)
        assert LIB.sphcast_tait_density(p, rho0, c0, gamma, 0.0) == pytest.approx(rho, rel=1e-13)
    # background pressure shifts P, and the inverse takes it back out
    p = LIB.sphcast_tait_pressure(1.01 * rho0, rho0, c0, gamma, 50.0)
    assert p == pytest.approx(B * (1.01**7 - 1) + 50.0, rel=1e-12)
    assert LIB.sphcast_tait_density(p, rho0, c0, gamma, 50.0) == pytest.approx(1.01 * rho0, rel=1e-13)
    # the general-gamma branch agrees with the gamma = 7 fast path
    assert LIB.sphcast_tait_pressure(1.01, 1.0, 3.0, 7.0000000001, 0.0) == pytest.approx(
        LIB.sphcast_tait_pressure(1.01, 1.0, 3.0, 7.0, 0.0), rel=1e-8)
