"""fix sphcast/wall kgc yes: the wall pressure by the first-order (linear-exact) CSPM fit.

tests/decks/wall_kgc.lmp puts a floor of 3 wall layers under a fluid block whose particles
are jittered off the lattice (0.2 dx) and whose pressure is a linear field
P = P0 + Gx x + Gy y (no gravity, no motion). After one force call the first wall layer's
P_b (from its rho through the Tait EOS) must equal the field at the wall particle to round-off
with `kgc yes` (2D and 3D, 1 and 2 ranks), while Shepard's (`kgc no`) is off by the
field's change over about a smoothing length (measured: 3e-3 of P0 in 2D), which the test
also asserts so that it cannot pass by accident. The second layer sees a single row of fluid
and keeps Shepard's value (f_wallbc[2], the fit's share of the updates, is 1/2). Adami's
hydrostatic tank with the fit meets the same acceptance as with Shepard's wall.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import DECKS, expect_error, read_dump_sorted, run_lmp_cli

RHO0, C0, P0, GX, GY, DX = 1000.0, 20.0, 2.0e4, 3000.0, -5000.0, 0.01
B = RHO0 * C0**2 / 7.0


def _first_layer_error(tmp_path, kgc: str, dim: int = 2, nprocs: int = 1,
                       procs: str = "* * *", side: str = "floor") -> tuple[float, float, str]:
    out = tmp_path / f"wall_{kgc}_{dim}_{nprocs}_{side}.dump"
    p = run_lmp_cli(DECKS / "wall_kgc.lmp", {"kgc": kgc, "dim": dim, "out": out,
                                              "procs": procs, "side": side},
                    nprocs=nprocs, cwd=tmp_path)
    d = read_dump_sorted(out)
    P = B * ((d["c_rr"] / RHO0) ** 7 - 1.0)
    exact = P0 + GX * d["x"] + GY * d["y"]
    # first layer (centres at y = -dx/2, or the ceiling's at H - 3 dx + dx/2), away from the
    # side ends of the wall
    y1 = -0.5 * DX if side == "floor" else 0.1 - 2.5 * DX
    m = (np.abs(d["y"] - y1) < 1e-9) & (d["x"] > 4 * DX) & (d["x"] < 0.3 - 4 * DX)
    assert m.sum() >= 20
    err = np.abs(P[m] - exact[m]) / P0
    share = [s for s in p.stdout.splitlines() if s.startswith("kgc share")][-1].split()[-1]
    return float(err.max()), float(np.mean(P[m] - exact[m]) / P0), share


def test_linear_field_exact_with_kgc_2d(tmp_path):
    err, _, share = _first_layer_error(tmp_path, "yes")
    assert err < 1e-10
    assert abs(float(share) - 0.5) < 1e-12    # layer 1 by the fit, layer 2 by Shepard


def test_shepard_misses_linear_field(tmp_path):
    err, mean, share = _first_layer_error(tmp_path, "no")
    assert err > 1e-3       # Shepard: about the field's change over a smoothing length
    assert float(share) == 0.0


def test_linear_field_exact_with_kgc_3d(tmp_path):
    err, _, _ = _first_layer_error(tmp_path, "yes", dim=3)
    assert err < 1e-10


@pytest.mark.parametrize("side", ["floor", "ceiling"])
def test_linear_field_exact_with_kgc_2_ranks(tmp_path, side):
    # the cut at x = 0.15 through the wall: wall particles with fluid pairs on both ranks.
    # Under the ceiling the pairs with fluid across the cut are kept by the fluid's rank
    # (newton on: the lower atom's), so the fit's moments need the reverse communication
    # (checked: it fails when they are not sent)
    err, _, share = _first_layer_error(tmp_path, "yes", nprocs=2, procs="2 1 1", side=side)
    assert err < 1e-10
    assert abs(float(share) - 0.5) < 1e-12


def test_kgc_bad_value():
    expect_error(["units si", "atom_style sph", "region b block 0 1 0 1 0 1",
                  "create_box 2 b", "group w type 2", "group f type 1",
                  "fix wallbc w sphcast/wall f kgc maybe"],
                 ["sphcast/wall", "kgc", "maybe"])


def test_hydrostatic_tank_with_wall_kgc():
    """Adami's tank (2D, dx = H/30, to t = 3) with the fit: the same acceptance as Shepard's
    wall (measured: rms 0.84 % against 0.85 % with kgc no, max speed 0.07 % of sqrt(gH))."""
    from sphcast.verify.cases import hydrostatic
    r = hydrostatic("adami", dim=2, ndx=30, tend=3.0, wallkgc="yes")
    assert r["rms_p"] < 0.02
    assert r["vmax"] < 0.01
    assert r["inside"] == 0
