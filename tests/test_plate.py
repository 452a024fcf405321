"""The main job end to end: ``sphcast fill inputs/casting/plate`` at dx = 2 mm on 2 MPI ranks
(STL -> sphcast mould -> the deck -> pictures), the whole fill (V/Q + 0.1 s, about 10 min on
2 cores). Checked here (the acceptance criteria at dx = 2 mm): nothing leaks, the injected mass
is rho0 Q t within one layer all the time and rho0 V at the end, the pour is never held, the
cavity is full (97 % of its lattice sites hold metal) within 5 % of V/Q, the metal packs at
one particle per lattice site, and the free surface in the plate is higher in the middle than
at the sides (t3); and 1 rank fills like 2 to t = 1.2 s, within 1 % of the cavity."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

from sphcast.casting import fill as fillmod
from sphcast.casting import plate

DX = 0.002
Q = 1.6e-5
RHO0 = 2371.0


DECK = ROOT / "inputs" / "casting" / "plate" / "in.plate"


def sphcast_fill(out, *args, case=DECK, timeout=2400, check=True):
    """`sphcast fill CASE -o OUT --quiet ARGS...` in a subprocess (the venv's bin on PATH,
    for mpirun and lmp; CASE the plate's deck unless given); the completed process."""
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    cmd = [sys.executable, "-m", "sphcast", "fill", str(case), "-o", str(out), "--quiet", *args]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=timeout)
    if check:
        assert p.returncode == 0, p.stderr[-3000:]
    return p


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    """The main job, the plate's case.toml (dumps every 0.02 s for the mound statistics),
    on 2 ranks; ``s`` is sphcast.casting.fill's plate analysis of its output, ``case`` the case
    path's own summary.json."""
    d = tmp_path_factory.mktemp("plate")
    text = (ROOT / "inputs" / "casting" / "plate" / "case.toml").read_text()
    stl = (ROOT / "inputs" / "casting" / "plate" / "plate.stl").as_posix()
    text = text.replace('stl = "plate.stl"', f'stl = "{stl}"').replace("[run]", "[run]\ndump = 0.02")
    (d / "case.toml").write_text(text)
    out = d / "plate_out"
    p = sphcast_fill(out, "--np", "2", case=d / "case.toml")
    s = fillmod.analyse(out, DX, Q)
    s["case"] = json.loads((out / "summary.json").read_text())
    return out, s, fillmod.read_fill(out), p.stderr


def test_outputs_exist(plate_run):
    out, s, _, err = plate_run
    for f in ("log.lammps", "fill.txt", "wall.arrival", "fill_sequence.png", "fill_curve.png",
              "last_to_fill.png", "risk.png", "report.md", "summary.json", "data.mould",
              "cavity.region", "casting.region", "in.casting", "paraview/metal.pvd"):
        assert (out / f).exists(), f
    assert "2 by 1 by 1 MPI processor grid" in (out / "log.lammps").read_text() or \
        "1 by 2 by 1" in (out / "log.lammps").read_text() or \
        "1 by 1 by 2" in (out / "log.lammps").read_text()
    # the driver's last line reports the fill and the leaks (see test_nothing_leaks)
    import re
    m = re.search(r"particles outside the mould \(max\): (\d+)", err)
    assert m and int(m.group(1)) <= 2, err[-500:]


def test_nothing_leaks(plate_run):
    """No metal leaves the mould, and none goes deeper than the first wall layer. Measured:
    at most one particle at a time slips into the first layer (past the plane of its
    centres, dx/2 outside the cavity) and comes back; with reinit this happens in a few of
    the 118 frames (docs/plate_deck.md). Allowed here: 2 at a time, 0 at the end."""
    out, s, fill, _ = plate_run
    assert s["max_outside"] <= 2
    assert fill[-1, 5] == 0
    # no atom lost: final atom count = wall particles + injected (the pour is over, so the
    # inlet's buffer has joined the metal: it makes no layers beyond the volume)
    nwall = int(next(l.split()[0] for l in (out / "data.mould").read_text().splitlines()
                     if l.endswith(" atoms")))
    m = RHO0 * DX**3
    assert fill[-1, 7] == nwall + round(fill[-1, 6] / m)
    # and the metal inside the cavity is all the metal injected
    assert fill[-1, 2] == pytest.approx(fill[-1, 6], rel=1e-9)
    # never deeper than halfway to the second wall layer (dx outside the cavity's faces) in
    # any frame, and at most 2 at a time past the plane of the first layer's centres
    # (sphcast.casting.fill.depth_outside; the sprue's top is open up to 2 dx)
    assert s["frames"] >= 40
    assert s["max_depth_dx"] <= 1.0, s["max_depth_dx"]
    assert s["max_past_first_layer"] <= 2, s["max_past_first_layer"]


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
    late = pour & (t > 1.25)
    assert np.all(np.abs(minj[late] / (RHO0 * Q * t[late]) - 1.0) < 0.01)
    # the sprue never backs up to its top: the pour is held less than 1 % of V/Q (measured:
    # 0 with reinit/floor 0.99, 0.047 s with floor 1 at the very end)
    assert s["pour_held"] < 0.01 * v / Q
    assert t[-1] >= v / Q + 0.09
    # the whole pour went in: rho0 V within one layer
    assert abs(minj[-1] - RHO0 * v) < layer * (1 + 1e-9)
    # the fill fraction is the metal's volume m/rho over V: within 1 % of the mass's, and
    # it reaches 99 % within 5 % of V/Q
    assert fill[-1, 1] == pytest.approx(fill[-1, 2] / (RHO0 * v), rel=0.01)
    assert abs(s["fill_time_99"] / (v / Q) - 1.0) < 0.05


def test_case_file_gives_the_decks_answers(plate_run):
    """The plate through case.toml against in.plate: the same mould (the data file byte for
    byte, as the deck's `sphcast mould ... --open` makes it) and the deck's answers of
    docs/plate_summary.json (made by the deck, dx = 2 mm, 2 ranks) within the noise: the
    cavity 99 % full within 1 %, the same injected mass, nothing outside at the end."""
    out, s, fill, _ = plate_run
    ref = json.loads((ROOT / "docs" / "plate_summary.json").read_text())
    assert abs(s["fill_time_99"] / ref["fill_time_99"] - 1.0) < 0.01, (s["fill_time_99"],
                                                                      ref["fill_time_99"])
    assert s["mass_injected"] == pytest.approx(ref["mass_injected"], rel=1e-4)
    assert fill[-1, 5] == 0 and s["case"]["final_outside"] == 0
    deck_data = out.parent / "deck.data"
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    subprocess.run([sys.executable, "-m", "sphcast", "mould", str(DECK.parent / "plate.stl"),
                    "--dx", str(DX), "--layers", "3", "-o", str(deck_data), "--open", "0.106",
                    "0.116", "-0.002", "0.008", "0.090", "1"], check=True, env=env,
                   capture_output=True)
    assert deck_data.read_bytes() == (out / "data.mould").read_bytes()
    # the casting answers: the plate's last-filled place is in the plate (not the sprue)
    c = s["case"]
    x, y, z = c["last_filled_location"]["position"]
    assert 0 <= x <= 0.1 and 0.012 <= z <= 0.052
    assert c["casting_sites_never_filled"] == 0 and 0 < c["risk_volume_fraction"] < 1


def test_surface_higher_in_the_middle(plate_run):
    _, s, _, _ = plate_run
    t3 = s["instants"][2]
    assert t3["plate_fraction"] >= 0.4, t3
    # t3: metal still enters in the middle: the middle is higher, by more than half a
    # particle (measured: 1.9-2.7 mm with buffer and reinit, 2.3 mm with the buffer alone,
    # 4.5 mm with neither). The flattening at t4 is not checked: at dx = 2 mm the t4 - t3
    # difference (a few tenths of a mm either way) is below one particle (docs/plate_deck.md).
    assert t3["middle_minus_sides"] > 0.5 * DX, t3


def test_fill_time_is_v_over_q(plate_run):
    """The cavity is full when 97 % of its 4,509 lattice sites hold metal within 0.75 dx (a
    disordered packing leaves about 1 % of sites farther from any particle, and the sprue's
    top layer is the meniscus). That time is V/Q within 5 %. A foam fails here: without
    fix sphcast/integrate's reinit the metal held 0.85 particles per site, took up 97.8 %
    of the sites at 2.05 s (0.91 V/Q), and the sprue overflowed (docs/plate_deck.md)."""
    _, s, _, _ = plate_run
    oc = s["occupied_curve"]
    t, occ = np.array(oc["time"]), np.array(oc["occupied"])
    full = np.flatnonzero(occ >= 0.97)
    assert len(full), f"never 97 % occupied (final {occ[-1]:.3f})"
    tfill = t[full[0]]
    assert abs(tfill / s["ideal_fill_time"] - 1.0) < 0.05, (tfill, s["ideal_fill_time"])
    # and not before: 90 % of V/Q still leaves sites empty
    assert np.all(occ[t < 0.9 * s["ideal_fill_time"]] < 0.95)


def test_metal_packs_at_the_lattice_density(plate_run):
    """At the end the metal holds one particle per lattice site: in the plate and in the
    runner, within 3 %. fix sphcast/inlet's buffer gives an entering particle its full
    kernel, and fix sphcast/integrate's reinit takes away the excess density of particles
    that were once at a free surface (docs/plate_deck.md: 0.53-0.61 with neither, 0.80-0.86
    with the buffer alone)."""
    out, s, _, _ = plate_run
    x = fillmod.read_frames(out)[-1]["x"]
    lo, hi = fillmod.plate_box()
    for name, (a, b) in {"plate": (lo, hi),
                         "runner": (np.array([0.06, 0.0, 0.0]), np.array([0.10, 0.006, 0.008]))
                         }.items():
        n = np.all((x >= a) & (x <= b), axis=1).sum()
        packing = n * DX**3 / np.prod(np.asarray(b) - np.asarray(a))
        assert 0.97 < packing < 1.03, (name, packing)


def test_one_rank_fills_like_two(plate_run, tmp_path):
    """The plate's fill curve on 1 rank within 1 % of the 2-rank run's (the
    fixture's), to t = 1.2 s (half the fill: the sprue, the runner and the plate's first
    half, the splash at the gate). The runs are not the same to the bit (the sums run in
    another order on 2 ranks and the splash is chaotic), so the fill fractions are compared:
    the largest |difference| over the rows of fill.txt (interpolated onto one set of times),
    as a fraction of the cavity, below 0.01 (measured at the 24 dump times: 0.0067; over the
    rows of fill.txt, as this test compares: 0.0054 at t = 0.45 s, the fill at 0.53 by 1.2 s)."""
    out2, _, fill2, _ = plate_run
    out1 = tmp_path / "plate_1rank"
    sphcast_fill(out1, "--np", "1", "--no-pictures", "-var", "tend", "1.2", "-var", "dump", "0.2",
                 timeout=1800)
    fill1 = fillmod.read_fill(out1)
    assert fill1[-1, 0] >= 1.19, fill1[-1]
    t = fill1[(fill1[:, 0] > 0.0) & (fill1[:, 0] <= 1.2), 0]
    f1 = np.interp(t, fill1[:, 0], fill1[:, 1])
    f2 = np.interp(t, fill2[:, 0], fill2[:, 1])
    assert f2[-1] > 0.3, f2[-1]                      # the metal is well into the plate by then
    d = np.abs(f1 - f2)
    assert d.max() < 0.01, (d.max(), t[np.argmax(d)])
    # the injected mass (column 6) is the same schedule on both: to one layer
    m1 = np.interp(t, fill1[:, 0], fill1[:, 6])
    m2 = np.interp(t, fill2[:, 0], fill2[:, 6])
    assert np.abs(m1 - m2).max() <= 26 * RHO0 * DX**3, np.abs(m1 - m2).max()


# ------------------------------------------------- the falling-head pour (-var pour head)
HB = 0.078    # the deck's default head: the sprue top, 78 mm above the plate's bottom


@pytest.fixture(scope="module")
def head_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plate_head") / "plate_head"
    sphcast_fill(out, "--np", "2", "-var", "dump", "0.02", "-var", "pour", "head")
    return out, json.loads((out / "summary.json").read_text()), fillmod.read_fill(out)


def _window_mean(s, a, b):
    mc = s["mound_curve"]
    pf, m = np.array(mc["plate_fraction"]), np.array(mc["middle_minus_sides"])
    k = (pf >= a) & (pf < b)
    assert k.sum() >= 4, (a, b, k.sum())
    return float(m[k].mean())


def test_head_pour_rate_mass_and_fill_time(head_run):
    """`-var pour head`: the inlet's rate is Q sqrt(1 - hm/Hb) (fix sphcast/inlet `flow
    v_qhead`), hm the metal's mean level in the plate. Checked: the logged rate is Q at the
    empty plate, never rises, and is Q sqrt(1 - 0.04/Hb) = 0.70 Q when the plate is full;
    the deck's tend is the Python fill time + 0.1 s (the two formulas agree); the injected mass is rho0 times the integral of the logged rate within
    1 % and rho0 V at the end; nothing leaks; the cavity is full (97 % of its lattice
    sites) within 5 % of the falling-head fill time, sphcast.casting.plate.head_fill_time (2.67 s,
    against V/Q = 2.25 s for the constant pour)."""
    out, s, fill = head_run
    assert s["pour"] == "head" and s["head"] == HB
    t, rate, minj = fill[:, 0], fill[:, 10], fill[:, 6]
    v = plate.cavity_volume()
    assert rate[0] == pytest.approx(Q, rel=1e-6)              # empty plate: Q
    pouring = minj < minj[-1]                                  # until the last layer
    assert rate[-1] == 0.0                                     # the pour is over
    # never rises, but for particles crossing the plate's bottom face at the gate (measured:
    # at most 0.12 % of Q, 10 particles at dx = 2 mm)
    assert np.all(np.diff(rate[pouring]) <= 5e-3 * Q)
    assert rate[pouring][-1] == pytest.approx(Q * np.sqrt(1 - 0.04 / HB), rel=0.05)
    # the injected mass against rho0 times the integral of the logged rate (trapezoids over
    # the thermo rows): within one layer (25 particles, a layer enters when the distance
    # travelled reaches dx) plus 0.5 % for the quadrature, and within 1 % once 100 layers
    # are in (as for the constant pour)
    vin = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    layer = 25 * RHO0 * DX**3
    dm = np.abs(minj[pouring] - RHO0 * vin[pouring])
    assert np.all(dm <= layer + 0.005 * minj[pouring]), dm.max() / layer
    late = pouring & (minj > 100 * layer)
    assert late.sum() > 20
    assert np.all(np.abs(minj[late] / (RHO0 * vin[late]) - 1.0) < 0.01)
    assert abs(minj[-1] - RHO0 * v) < layer * (1 + 1e-9)
    assert s["max_outside"] <= 2 and fill[-1, 5] == 0
    assert s["ideal_fill_time"] == pytest.approx(plate.head_fill_time(Q, HB), rel=1e-12)
    tend = next(float(l.split()[-1]) for l in (out / "log.lammps").read_text().splitlines()
                if l.startswith("sphcast fill: tend "))
    assert tend == pytest.approx(plate.head_fill_time(Q, HB) + 0.1, rel=1e-9)
    oc = s["occupied_curve"]
    tt, occ = np.array(oc["time"]), np.array(oc["occupied"])
    full = np.flatnonzero(occ >= 0.97)
    assert len(full), f"never 97 % occupied (final {occ[-1]:.3f})"
    assert abs(tt[full[0]] / s["ideal_fill_time"] - 1.0) < 0.05, (tt[full[0]], s["ideal_fill_time"])


def test_head_pour_surface_flattens_at_t4(head_run):
    """The paper's t3 and t4 (the paper's section 2; docs/model.md) with the falling head: at t3 (45 % of the
    plate) the surface is higher in the middle than at the sides, and at t4 (80 %) it is
    flatter than at t3. The mound over the gate is about the gate jet's stagnation head
    v^2/2g (docs/plate_deck.md), and v falls with the rate: Q(80 %)^2 / Q(45 %)^2 = 0.77 by the
    law. Measured at dx = 2 mm (this test's run, dumps every 0.02 s): t3 +2.6,
    t4 +0.8 mm; the constant pour (plate_run): +2.1, +2.3 mm. The surface sloshes (a period
    of about 17 % of the plate's fill), so the two instants alone are a weak test: a constant
    pour with dumps every 0.05 s had its t4 below its t3 (+2.0, +1.7 mm), and at dx = 1 mm
    the constant pour's t4 was above its t3 in all four runs. The next test checks the
    mechanism."""
    _, s, _ = head_run
    t3, t4 = s["instants"][2], s["instants"][3]
    assert t3["plate_fraction"] >= 0.4 and t4["plate_fraction"] >= 0.75
    assert t3["middle_minus_sides"] > 0.5 * DX, t3
    assert t4["middle_minus_sides"] < t3["middle_minus_sides"], (t3, t4)


def test_head_pour_lowers_the_late_mound_as_v_squared(plate_run, head_run):
    """Why t4 flattens with the falling head and not with the constant pour: the mound is
    the stagnation head of the gate jet, v^2/2g, and the falling head lowers v^2 by
    Q(hm)^2/Q^2 = 1 - hm/Hb. Over 65-85 % of the plate (hm about 30 mm) that is 0.62: the
    mean mound of the falling-head run is below 0.8 of the constant run's (the two fixtures
    of this module; measured: 0.49 here (1.10 against 2.26 mm), 0.47 with
    dumps every 0.05 s, 0.63 at dx = 1 mm, where the
    means of every fifth of the fill follow the constant run's times 1 - hm/Hb within
    0.2 mm, docs/plate_deck.md)."""
    _, sc, _, _ = plate_run
    _, sh, _ = head_run
    const, head = _window_mean(sc, 0.65, 0.85), _window_mean(sh, 0.65, 0.85)
    assert const > 0.5 * DX, const
    assert head < 0.8 * const, (head, const)


@pytest.mark.parametrize("var,words", [(("pour", "gravity"), ["-var pour gravity", "constant or head"]),
                                       (("Hb", "0.03"), ["-var Hb 0.03", "above the plate top"])])
def test_pour_variables_are_checked(tmp_path, var, words):
    """A pour the deck does not know, or a head below the plate's top, stops the deck at once
    with an ERROR line naming the variable and its value (before the mould is made)."""
    p = sphcast_fill(tmp_path / "bad", "--no-pictures", "-var", var[0], var[1], timeout=300,
                     check=False)
    assert p.returncode != 0
    text = p.stdout + p.stderr + "".join(f.read_text() for f in (tmp_path / "bad").glob("*.txt"))
    log = tmp_path / "bad" / "log.lammps"
    if log.exists():
        text += log.read_text()
    assert "ERROR" in text and all(w in text for w in words), text[-2000:]
