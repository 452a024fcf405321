"""Kernel gradient correction (`kgc yes`) and Monaghan's tensile correction (`tensile`) of
pair_style sphcast, docs/pair_sphcast.md.

- kgc: the corrected gradient of a linear field is exact to round-off on a disordered
  particle set (2D and 3D). It is read through the continuity term, which with kgc is
  d rho_i/dt = sum_j m_j v_ij . L_i grad_i W_ij: for a velocity field v = (a . x) e_k at
  uniform density, d rho_i/dt = -rho0 a_k exactly (k = x, y, z gives the whole gradient).
- kgc conserves linear momentum, gives the same forces with newton on and off and on 1 and 2
  ranks (L of the ghosts by forward communication, M of the ghosts by reverse).
- kgc lowers the Taylor-Green error (50 x 50, the shipped shifting setup).
- tensile: a periodic box stretched below rho0 (P < 0 everywhere) clumps without the
  correction and keeps its particles apart with it (smallest pair distance).
- one test per new error message.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import DECKS, expect_error, gather, lmp, read_dump_sorted, run_lmp_cli
from sphcast.verify.cases import taylor_green

STRETCHED = DECKS / "in.stretched"


def disordered_block(dim: int, n: int, a: tuple, k: int, kgc: str, newton="on"):
    """n^dim particles on a lattice (dx = 1 mm) displaced by up to 0.25 dx (deterministic),
    uniform rho = rho0, equal masses, velocity (a . x) e_k, no boundaries (f f f/p): drho
    after the setup force call and the positions."""
    dx = 0.001
    L = n * dx
    z = f"0 {L}" if dim == 3 else f"{-0.5 * dx} {0.5 * dx}"
    dot = f"{a[0]}*x+{a[1]}*y" + (f"+{a[2]}*z" if dim == 3 else "")
    comp = ["0.0", "0.0", "0.0"]
    comp[k] = "v_f"
    cmds = [
        "units si", f"dimension {dim}", f"newton {newton}", "atom_style sph",
        "boundary f f " + ("f" if dim == 3 else "p"), "atom_modify map array",
        f"region box block {-2 * dx} {L + 2 * dx} {-2 * dx} {L + 2 * dx} "
        + (f"{-2 * dx} {L + 2 * dx}" if dim == 3 else z) + " units box",
        "create_box 1 box",
        f"lattice {'sc' if dim == 3 else 'sq'} {dx} origin 0.5 0.5 {0.5 if dim == 3 else 0.0}",
        f"region blk block 0 {L} 0 {L} " + (f"0 {L}" if dim == 3 else "INF INF") + " units box",
        "create_atoms 1 region blk", f"mass 1 {1000.0 * dx**dim}",
        f"variable ddx atom 0.25*{dx}*sin(7919.0*x+104729.0*y+3.0*z)",
        f"variable ddy atom 0.25*{dx}*sin(15485863.0*x+32452843.0*y+7.0*z+1.0)",
        f"variable ddz atom 0.25*{dx}*sin(49979687.0*x+86028121.0*y+13.0*z+2.0)",
        "displace_atoms all move v_ddx v_ddy " + ("v_ddz" if dim == 3 else "NULL") + " units box",
        "set group all sph/rho 1000.0",
        f"variable f atom {dot}",
        f"variable vx atom {comp[0]}".replace("v_f", dot),
        f"variable vy atom {comp[1]}".replace("v_f", dot),
        f"variable vz atom {comp[2]}".replace("v_f", dot),
        "velocity all set v_vx v_vy " + ("v_vz" if dim == 3 else "NULL") + " units box",
        f"pair_style sphcast kernel wendland kgc {kgc} diffusion none",
        f"pair_coeff 1 1 1000.0 10.0 0.0 {1.3 * dx}", f"neighbor {0.3 * dx} bin",
        "fix int all sphcast/integrate", "timestep 1e-6", "run 0",
    ]
    l = lmp()
    for c in cmds:
        l.command(c)
    d, x = gather(l, "drho", 1), gather(l, "x", 3)
    l.close()
    return d, x, L


def lambda_min(x: np.ndarray, dim: int, h: float, V: float) -> np.ndarray:
    """Smallest eigenvalue of M_i = - sum_j V_j F_ij x_ij (x) x_ij (Wendland C2, as the style
    sums it), per particle: the guard's variable (docs/pair_sphcast.md)."""
    ad = 7.0 / (4.0 * np.pi) if dim == 2 else 21.0 / (16.0 * np.pi)
    p = x[:, :dim]
    tree = cKDTree(p)
    out = np.empty(len(p))
    for i in range(len(p)):
        js = [j for j in tree.query_ball_point(p[i], 2 * h) if j != i]
        d = p[i] - p[js]
        r = np.linalg.norm(d, axis=1)
        F = -5.0 * ad / h ** (dim + 2) * (1.0 - 0.5 * r / h) ** 3
        M = np.einsum("k,ka,kb->ab", -V * F, d, d)
        out[i] = np.linalg.eigvalsh(M).min()
    return out


@pytest.mark.parametrize("dim,n", [(2, 20), (3, 11)])
def test_kgc_gradient_of_a_linear_field_is_exact(dim, n, record_property):
    """Exact (to round-off) wherever the guard leaves the full correction (lmin >= 0.75):
    the particles whose support lies inside the block, but for the few (14 % in 2D, 2 % in
    3D) whose lmin the disorder of up to 0.25 dx pulls below 0.75 (partly corrected)."""
    a = (3.0, -2.0, 1.5)[:dim]
    h = 1.3e-3
    errs = {"yes": [], "no": []}
    for k in range(dim):
        for kgc in ("yes", "no"):
            d, x, L = disordered_block(dim, n, a, k, kgc)
            if k == 0 and kgc == "yes":
                # particles whose full support lies inside the block (1 dx margin for the
                # displacement): there M_i is well conditioned and L_i = M_i^-1 exactly
                inner = np.all((x[:, :dim] > 2 * h + 1e-3) & (x[:, :dim] < L - 2 * h - 1e-3),
                               axis=1)
                lmin = lambda_min(x, dim, h, 1e-3**dim)
                full = inner & (lmin >= 0.75)    # s = 1: L_i = M_i^-1
                assert full.sum() >= 0.8 * inner.sum() and full.sum() >= 40
            grad_k = -d[full] / 1000.0    # the estimate of d(a . x)/dx_k
            errs[kgc].append(np.abs(grad_k - a[k]).max() / np.abs(a).max())
    e_yes, e_no = max(errs["yes"]), max(errs["no"])
    record_property(f"grad_err_kgc_{dim}d", e_yes)
    record_property(f"grad_err_plain_{dim}d", e_no)
    print(f"\n{dim}D linear-field gradient on {full.sum()} of {inner.sum()} inner particles "
          f"(lmin {lmin[inner].min():.3f}-{lmin[inner].max():.3f}): max relative error kgc "
          f"{e_yes:.2e}, plain {e_no:.2e}")
    assert e_yes < 1e-10
    assert e_no > 1e-2    # the disorder is large enough to matter without the correction


def _stretched(tmp_path, name, nprocs=1, **vars):
    out = tmp_path / f"{name}_dump"
    run_lmp_cli(STRETCHED, dict(vars, out=out.name), nprocs=nprocs, cwd=tmp_path)
    return read_dump_sorted(out)


@pytest.mark.parametrize("corr", [dict(kgc="yes"), dict(kgc="yes", tensile="0.3 4")],
                         ids=["kgc", "kgc+tensile"])
def test_kgc_newton_ranks_and_momentum(tmp_path, corr):
    """20 steps of the stretched box (disordered, random velocities): forces and drho equal
    under newton on/off and on 1/2 ranks; the forces sum to zero (pair forces antisymmetric)."""
    common = dict(n=16, steps=20, disp=0.25, **corr)
    a = _stretched(tmp_path, "on", newton="on", **common)
    b = _stretched(tmp_path, "off", newton="off", **common)
    c = _stretched(tmp_path, "two", nprocs=2, **common)
    fa = np.abs(a["fx"]).max()
    for other in (b, c):
        for key in ("x", "y"):
            assert np.abs(a[key] - other[key]).max() < 1e-12
        for key in ("fx", "fy"):
            assert np.abs(a[key] - other[key]).max() < 1e-9 * fa
        assert np.abs(a["c_drho"] - other["c_drho"]).max() < 1e-9 * np.abs(a["c_drho"]).max()
    assert abs(a["fx"].sum()) < 1e-12 * fa * len(a["fx"])
    assert abs(a["fy"].sum()) < 1e-12 * fa * len(a["fy"])


def nearest(d, n, dx=0.01):
    """Nearest-neighbour distance of every particle, in dx (periodic box of n dx)."""
    x = np.column_stack([d["x"], d["y"]]) % (n * dx)
    dist, _ = cKDTree(x, boxsize=n * dx).query(x, k=2)
    return dist[:, 1] / dx


def test_tensile_correction_prevents_clumping(tmp_path, record_property):
    """The box at rho = 0.99 rho0, P = -0.068 B < 0 everywhere, mu = 0.2, 1500 steps (about
    200 acoustic times dx / c0). Without the correction particles pair up: the smallest
    distance falls far below dx and a fifth of the particles have a neighbour closer than
    dx/2 (the clumping index). With tensile yes (eps 0.2, n 4) no particle comes closer
    than dx/2."""
    plain = nearest(_stretched(tmp_path, "plain", tensile="no", mu=0.2), 24)
    corr = nearest(_stretched(tmp_path, "tens", tensile="yes", mu=0.2), 24)
    res = {"min_plain": plain.min(), "min_tensile": corr.min(),
           "clump_plain": (plain < 0.5).mean(), "clump_tensile": (corr < 0.5).mean()}
    for k, v in res.items():
        record_property(k, float(v))
    print(f"\nstretched box, 1500 steps: smallest pair distance {res['min_plain']:.3f} dx "
          f"without, {res['min_tensile']:.3f} dx with tensile yes; fraction of particles with "
          f"a neighbour closer than dx/2: {res['clump_plain']:.3f} / {res['clump_tensile']:.3f}")
    assert res["min_tensile"] > 0.5
    assert res["clump_tensile"] == 0.0
    assert res["min_plain"] < 0.25
    assert res["clump_plain"] > 0.1


def test_kgc_lowers_the_taylor_green_error(record_property):
    """50 x 50, the shipped setup (wendland, h = 1.5 dx, pb = 0, shifting A = 6), t = 1."""
    setup = dict(kernel="wendland", hfac=1.5, pb=0.0, shiftA=6)
    plain = taylor_green("sphcast", N=50, **setup)
    corr = taylor_green("sphcast", N=50, kgc="yes", **setup)
    for k in ("vmax_err", "amp_err", "wall_s"):
        record_property(f"plain_{k}", plain[k])
        record_property(f"kgc_{k}", corr[k])
    print(f"\nTaylor-Green 50x50 t={corr['t']:.3f}: amplitude error plain {plain['amp_err']:+.4f} "
          f"kgc {corr['amp_err']:+.4f}; peak speed plain {plain['vmax_err']:+.4f} kgc "
          f"{corr['vmax_err']:+.4f} ({plain['wall_s']:.0f} s, {corr['wall_s']:.0f} s)")
    assert corr["t"] >= 1.0
    assert abs(corr["amp_err"]) < abs(plain["amp_err"])


# ------------------------------------------------------------------ argument errors
BOX = [
    "units si", "dimension 2", "atom_style sph", "boundary p p p",
    "region box block 0 0.01 0 0.01 -0.0005 0.0005", "create_box 1 box",
]
ERROR_CASES = [
    ("kgc maybe", ["Pair style sphcast", "kgc maybe", "yes or no"]),
    ("kgc", ["Pair style sphcast", "keyword kgc needs a value"]),
    ("tensile strong", ["Pair style sphcast", "tensile strong", "yes, no or EPS N"]),
    ("tensile 0.2", ["Pair style sphcast", "tensile 0.2", "integer exponent N"]),
    ("tensile 0.2 2.5", ["Pair style sphcast", "tensile 0.2", "integer exponent N"]),
    ("tensile 0 4", ["Pair style sphcast", "tensile EPS 0", "(0,1]"]),
    ("tensile 1e400 4", ["Pair style sphcast", "1e400", "range of a double"]),
    ("tensile 0.2 0", ["Pair style sphcast", "tensile N 0", "1..16"]),
    ("tensile 0.2 99999999999", ["Pair style sphcast", "99999999999", "range of an int"]),
]


@pytest.mark.parametrize("args,words", ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
def test_pair_style_errors(args, words):
    expect_error(BOX + ["pair_style sphcast kernel cubic " + args], words)


def test_tensile_yes_and_default_values_agree(tmp_path):
    """tensile yes is tensile 0.2 4 (Monaghan 2000); tensile no after it turns it off."""
    a = _stretched(tmp_path, "yes", n=12, steps=10, tensile="yes")
    b = _stretched(tmp_path, "num", n=12, steps=10, tensile="0.2 4")
    assert np.array_equal(a["fx"], b["fx"])
    c = _stretched(tmp_path, "no", n=12, steps=10, tensile="no")
    d = _stretched(tmp_path, "yesno", n=12, steps=10, tensile="yes tensile no")
    assert np.array_equal(c["fx"], d["fx"])
    assert not np.array_equal(a["fx"], c["fx"])
