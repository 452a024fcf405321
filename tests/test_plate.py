"""The main job end to end: ``sphcast fill inputs/casting/plate`` at dx = 2 mm on 2 MPI ranks
(STL -> sphcast mould -> the deck -> pictures). Acceptance of issue 4: nothing leaks, the
injected mass is rho0 Q t (within one layer, and within 1 % at the end of the pour), the
cavity is full at V/Q within 5 %, and the free surface in the plate is higher in the middle
than at the sides while the plate fills (t3) and flatter later (t4)."""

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


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plate") / "plate_out"
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    cmd = [sys.executable, "-m", "sphcast", "fill", str(ROOT / "inputs" / "casting" / "plate"),
           "-o", str(out), "--np", "2", "--quiet", "-var", "dump", "0.02"]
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
    # no atom lost: final atom count = wall particles + injected
    nwall = int(next(l.split()[0] for l in (out / "data.plate").read_text().splitlines()
                     if l.endswith(" atoms")))
    m = RHO0 * DX**3
    assert fill[-1, 7] == nwall + round(fill[-1, 6] / m)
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
    # ... so within 1 % after 0.1 s, and at the end all of rho0 V (within a layer)
    assert s["pour_held"] == 0.0                  # the sprue never overflowed
    late = t[pour] > 0.1
    assert np.all(np.abs(minj[pour][late] / ideal[late] - 1.0) < 0.01)
    assert abs(minj[-1] / (RHO0 * v) - 1.0) < 0.01


def test_fill_time(plate_run):
    _, s, fill, _ = plate_run
    ideal = plate.cavity_volume() / Q
    assert s["fill_time_99"] is not None, "the cavity never got 99 % full"
    assert abs(s["fill_time_99"] / (0.99 * ideal) - 1.0) < 0.05
    assert s["final_fill"] > 0.99


def test_surface_higher_in_the_middle_then_flatter(plate_run):
    _, s, _, _ = plate_run
    inst = s["instants"]
    t3, t4 = inst[2], inst[3]
    # t3: metal still enters in the middle: the middle is at least a particle higher
    assert t3["middle_minus_sides"] > DX, t3
    # t4: the surface has flattened (relative to t3)
    assert t4["middle_minus_sides"] < t3["middle_minus_sides"], (t3, t4)
    assert t3["time"] < t4["time"]
