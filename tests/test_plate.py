"""The main job end to end: ``sphcast fill inputs/casting/plate`` at dx = 2 mm on 2 MPI ranks
(STL -> sphcast mould -> the deck -> pictures), run to t = 1.2 s (the plate about half full;
the whole fill takes 7-10 min on 2 cores, too long for CI). Checked here: nothing leaks, the
injected mass is rho0 Q t within one layer all the time, the pour is never held,
and the free surface in the plate is higher in the middle than at the sides (t3).

NOT checked (they fail at dx = 2 mm, see docs/casting.md): fill time V/Q within 5 % and the
flattening at t4. The dx = 2 mm runner and ingate, 3-4 particles across, carry the metal
with a gap at the walls: at plate 60 % (t = 1.42 s) the sprue is full, the pour is held and
metal overflows the sprue's top."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

from sphcast import fill as fillmod
from sphcast import plate

DX = 0.002
Q = 1.6e-5
RHO0 = 2371.0
TEND = 1.2


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plate") / "plate_out"
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    cmd = [sys.executable, "-m", "sphcast", "fill", str(ROOT / "inputs" / "casting" / "plate"),
           "-o", str(out), "--np", "2", "--quiet", "-var", "dump", "0.02", "-var", "tend", str(TEND)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=1500)
    assert p.returncode == 0, p.stderr[-3000:]
    return out, json.loads((out / "summary.json").read_text()), fillmod.read_fill(out), p.stderr


def test_outputs_exist(plate_run):
    out, s, _, err = plate_run
    for f in ("log.lammps", "fill.txt", "wall.arrival", "fill_sequence.png", "fill_curve.png",
              "last_to_fill.png", "summary.json", "data.plate", "cavity.region"):
        assert (out / f).exists(), f
    assert "2 by 1 by 1 MPI processor grid" in (out / "log.lammps").read_text() or \
        "1 by 2 by 1" in (out / "log.lammps").read_text() or \
        "1 by 1 by 2" in (out / "log.lammps").read_text()
    assert "particles outside the mould (max): 0" in err


def test_nothing_leaks(plate_run):
    out, s, fill, _ = plate_run
    assert s["max_outside"] == 0
    assert np.all(fill[:, 5] == 0)
    # no atom lost: final atom count = wall particles + injected + the inlet's buffer
    nwall = int(next(l.split()[0] for l in (out / "data.plate").read_text().splitlines()
                     if l.endswith(" atoms")))
    m = RHO0 * DX**3
    buffer = 3 * 25                               # buffer 3 layers of the 5 x 5 patch
    assert fill[-1, 7] == nwall + round(fill[-1, 6] / m) + buffer
    # and the metal inside the cavity is all the metal injected
    assert fill[-1, 2] == pytest.approx(fill[-1, 6], rel=1e-9)


def test_injected_mass_is_rho0_q_t(plate_run):
    _, s, fill, _ = plate_run
    v = plate.cavity_volume()
    layer = 25 * RHO0 * DX**3                     # 5 x 5 lattice points on the sprue top
    t, minj = fill[:, 0], fill[:, 6]
    pour = t < v / Q - 0.01
    ideal = RHO0 * Q * t[pour]
    # within one layer all the time (a layer enters every N dx^3 / Q) ...
    assert np.all(ideal - minj[pour] > -1e-12)
    assert np.all(ideal - minj[pour] < layer * (1 + 1e-9))
    # ... hence within 1 % once 100 layers are in (t > 1.25 s at dx = 2 mm; 0.16 s at 1 mm)
    assert s["pour_held"] == 0.0                  # the sprue never overflowed
    assert t[-1] >= TEND - 1e-3
    # the fill fraction is the metal's volume m/rho over V: within 1 % of the mass's
    assert fill[-1, 1] == pytest.approx(fill[-1, 2] / (RHO0 * v), rel=0.01)


def test_surface_higher_in_the_middle(plate_run):
    _, s, _, _ = plate_run
    t3 = s["instants"][2]
    assert t3["plate_fraction"] >= 0.4, t3
    # t3: metal still enters in the middle: the middle is higher, by more than half a
    # particle (measured: 2.3 mm with the inlet buffer, 4.5 mm without)
    assert t3["middle_minus_sides"] > 0.5 * DX, t3


def test_metal_packs_near_the_lattice_density(plate_run):
    """The metal that has gathered in the runner holds close to one particle per lattice
    site: fix sphcast/inlet's buffer gives an entering particle its full kernel. Without it
    (buffer 0) the continuity density keeps a +0.3 rho0 offset from the inlet and the runner
    packs at 0.53-0.56 (docs/casting.md); with buffer 3 it was 0.80-0.82."""
    out, _, _, _ = plate_run
    fr = fillmod.read_frames(out)[-1]
    x = fr["x"]
    lo, hi = np.array([0.06, 0.0, 0.0]), np.array([0.10, 0.006, 0.008])
    n = np.all((x >= lo) & (x <= hi), axis=1).sum()
    occupancy = n * DX**3 / np.prod(hi - lo)
    assert occupancy > 0.72, occupancy
