"""``sphcast fill CASE.toml`` end to end on a mould made here (neither shipped example): a box
cavity fed by an L-shaped running system (a sprue down to the floor, a runner along it),
built with trimesh + manifold3d, at dx = 2 mm on 2 MPI ranks.

Checked: the mass inside is rho0 times the poured volume within 1 %, no particle leaves the
mould, the cavity is 99 % full within 5 % of V/Q, every picture and the report are written,
the ParaView series reads back (each frame's point count is that frame's metal count), and
the generated in.casting rerun under plain ``mpirun lmp`` gives the same first 100 steps to
1e-12 (150 steps: the first dump frame after step 0 is at step 148).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from sphcast.io import read_dump

MM = 1e-3
RHO0 = 2371.0
# (lo, hi) in mm: the casting, the runner, the sprue (its top the inlet)
BOXES = [((0, 0, 0), (30, 10, 20)), ((30, 2, 0), (44, 8, 6)), ((44, 2, 0), (50, 8, 40))]
VOLUME = sum(np.prod(np.subtract(h, l)) for l, h in BOXES) * MM**3
Q = 1.2e-5


def l_mould(path):
    """The cavity as one watertight STL (mm): the runner reaches 1 mm into the casting and
    into the sprue, so the boolean union has no coplanar seams; the volume is the boxes'."""
    import trimesh

    grow = [((0, 0, 0), (0, 0, 0)), ((-1, 0, 0), (1, 0, 0)), ((0, 0, 0), (0, 0, 0))]
    parts = [trimesh.creation.box(bounds=[np.add(lo, g[0]), np.add(hi, g[1])])
             for (lo, hi), g in zip(BOXES, grow)]
    m = trimesh.boolean.union(parts, engine="manifold")
    assert m.is_watertight and abs(m.volume * MM**3 / VOLUME - 1) < 1e-9
    m.export(path)


CASE = """
[mould]
stl = "l.stl"
units = "mm"
[mould.casting]
box = [0, 30, 0, 10, 0, 20]
[metal]
preset = "A356"
[pour]
centre = [47, 5, 40]
normal = [0, 0, -1]
shape = "rectangle"
size = [6, 6]
flow = {q}
[run]
dx = 0.002
np = 2
end = "time"
time = {tend}
dump = 0.004
thermo = 50
[probes]
points = [[15, 5, 2], [15, 5, 18]]
names = ["bottom", "top"]
"""


def sphcast(*args, cwd, timeout=1200):
    return sphcast_module("sphcast", *args, cwd=cwd, timeout=timeout)


@pytest.fixture(scope="module")
def l_case(tmp_path_factory):
    d = tmp_path_factory.mktemp("lcase")
    l_mould(d / "l.stl")
    (d / "case.toml").write_text(CASE.format(q=Q, tend=1.15 * VOLUME / Q))
    p = sphcast("fill", "case.toml", "-o", "out", "--quiet", cwd=d)
    assert p.returncode == 0, p.stderr[-3000:]
    out = d / "out"
    return d, out, json.loads((out / "summary.json").read_text())


def test_mass_and_leaks(l_case):
    _, out, s = l_case
    # nothing outside at the end, and no metal ever got past the first wall layer's plane
    # by more than half a spacing (the wall is 3 layers: nothing went through it)
    assert s["final_outside"] == 0 and s["max_depth_dx"] < 1.5, s["max_depth_dx"]
    assert s["mass_inside"] == pytest.approx(RHO0 * VOLUME, rel=0.01)
    assert s["mass_balance"] == pytest.approx(1.0, abs=1e-9)
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "complete" and status["ranks"] == 2


def test_probes_read_the_fill(l_case):
    """[probes]: the gauge 2 mm above the casting's floor is reached before the one 2 mm
    under its top (which a splash wets early), and covered for good first; the rising
    level covers the top one at (300 z + 36 z + 504 mm^3) / Q = 0.546 s for z = 18 mm
    (casting and sprue as communicating vessels over the full runner; within 15 %); at the
    end the deeper gauge reads the higher pressure, both positive and below the head of a
    cavity full to the sprue top (rho0 g (40 mm - z)); probes.txt has a block of both
    gauges per fill.txt row."""
    _, out, s = l_case
    g = {p["name"]: p for p in s["probes"]}
    assert set(g) == {"bottom", "top"} and g["top"]["at"] == [15, 5, 18]
    b, t = g["bottom"], g["top"]
    assert b["t_wet"] < t["t_wet"] and b["t_covered"] < t["t_covered"]
    assert t["t_covered"] == pytest.approx(0.546, rel=0.15), t["t_covered"]
    rg = RHO0 * 9.81 * MM
    assert 0 < t["p_final"] < b["p_final"] < rg * 38 * 1.2, (t["p_final"], b["p_final"])
    from sphcast.casting.answers import read_probes

    steps, vals = read_probes(out / "probes.txt")
    assert vals.shape[1:] == (2, 6) and len(steps) >= 0.9 * len(np.loadtxt(out / "fill.txt"))
    assert "gauge bottom at (15, 5, 2) mm" in (out / "report.md").read_text()


def test_fill_time_is_v_over_q(l_case):
    _, _, s = l_case
    assert s["ideal_fill_time"] == pytest.approx(VOLUME / Q, rel=1e-6)
    assert abs(s["fill_time_99"] / (VOLUME / Q) - 1.0) < 0.05, s["fill_time_99"]
    # the casting (the box) fills before the sprue does
    assert s["casting_full_time"] < s["fill_time_99"]
    # the last place of the casting to fill is in its top, the far end from the ingate
    lv = s["last_filled_location"]["position"]
    assert lv[2] > 14 and s["casting_sites_never_filled"] == 0


def test_every_answer_is_written(l_case):
    _, out, s = l_case
    for f in ("in.casting", "data.mould", "fill_sequence.png", "fill_curve.png",
              "last_to_fill.png", "risk.png", "report.md", "summary.json",
              "paraview/metal.pvd", "paraview/mould.vtu"):
        assert (out / f).is_file(), f
    assert s["views"] == ["xz", "xy"]           # the box's two largest projections
    assert [round(i["casting_fraction"], 2) >= f for i, f in
            zip(s["instants"], (0.25, 0.5, 0.75, 0.95))] == [True] * 4
    assert 0.0 <= s["risk_volume_fraction"] <= 1.0
    rep = (out / "report.md").read_text()
    assert "Made by: `sphcast fill case.toml`" in rep and "filled under risk" in rep


def test_paraview_series_reads_back(l_case):
    import meshio

    _, out, s = l_case
    pvd = (out / "paraview" / "metal.pvd").read_text()
    files = [line.split('file="')[1].split('"')[0] for line in pvd.splitlines() if "file=" in line]
    dumps = sorted(out.glob("metal.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    dumps = [p for p in dumps if read_dump(p)["natoms"] > 0]
    assert len(files) == len(dumps) == s["frames"] > 10
    for f, dmp in list(zip(files, dumps))[:: max(1, len(files) // 6)]:
        m = meshio.read(out / "paraview" / f)
        d = read_dump(dmp)
        assert len(m.points) == d["natoms"]
        np.testing.assert_allclose(m.points[:, 0], d["x"])
        assert {"velocity", "rho", "pressure", "fill_time", "surface"} <= set(m.point_data)
    mould = meshio.read(out / "paraview" / "mould.vtu")
    assert "first_arrival" in mould.point_data and mould.point_data["casting_surface"].sum() > 0


def test_generated_deck_reruns_under_plain_lmp(l_case):
    """mpirun -np 2 lmp -in OUT/in.casting -var out OTHER -var nsteps 150: every dump frame
    of those steps (the first after step 0 falls at step 148) equals the fill's own to
    1e-12."""
    from sphcast import lmp_command, lmp_env

    d, out, _ = l_case
    other = d / "rerun"
    mpirun = os.path.join(os.path.dirname(sys.executable), "mpirun")
    env = lmp_env()
    p = subprocess.run([mpirun, "-np", "2", *lmp_command(), "-in", str(out / "in.casting"),
                        "-var", "out", str(other), "-var", "nsteps", "150", "-log", "none"],
                       capture_output=True, text=True, env=env, cwd=d, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:]
    frames = sorted(other.glob("metal.*.dump"))
    steps = [int(f.name.split(".")[1]) for f in frames]
    assert max(steps) >= 100 and len(frames) >= 2      # a frame beyond step 100
    for f in frames:
        a, b = read_dump(f), read_dump(out / f.name)
        assert a["natoms"] == b["natoms"]
        for k in ("x", "y", "z", "vx", "vy", "vz", "c_rho"):
            np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-12)


def test_casting_benchmark_writes_its_table(tmp_path):
    """sphcast bench --casting at a toy size (the plate to 0.15 s, once each way)
    writes a well-formed section (no assertion on any time: speed lives in docs/)."""
    out = tmp_path / "perf.md"
    out.write_text("# Performance\n")
    p = sphcast_module("sphcast.verify.bench", "--casting", "--tend", "0.15", "--repeat", "1",
                       "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    text = out.read_text()
    assert text.startswith("# Performance\n") and "<!-- /casting -->" in text
    rows = {r.split("|")[1].strip(): [float(c) for c in r.split("|")[2:4]]
            for r in text.splitlines() if r.startswith("| plate deck") or r.startswith("| case")
            or r.startswith("| ratio")}
    assert set(rows) == {"plate deck", "case file", "ratio"}
    assert all(v > 0 for r in rows.values() for v in r)
    # the ratio is of the unrounded medians; the table prints them to 0.05 s
    (c, d) = rows["case file"][1], rows["plate deck"][1]
    assert (c - 0.05) / (d + 0.05) - 1e-3 <= rows["ratio"][1] <= (c + 0.05) / (d - 0.05) + 1e-3


def sphcast_module(module, *args, cwd, timeout=1200):
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    return subprocess.run([sys.executable, "-m", module, *args], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=timeout)


def test_thermal_case_dumps_temperature(tmp_path):
    """[thermal] enabled: fix sphcast/thermal joins the deck, the ParaView frames carry T and
    the solid fraction, and the summary the temperatures (0.15 s, 1 rank): the metal is
    poured at A356's 700 C and cools towards the 150 C mould, still liquid (fs 0)."""
    import meshio

    l_mould(tmp_path / "l.stl")
    (tmp_path / "case.toml").write_text(CASE.format(q=Q, tend=0.15)
                                        + "\n[thermal]\nenabled = true\nmould_temperature = 150\n")
    p = sphcast("fill", "case.toml", "-o", "out", "--quiet", "--np", "1", cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    out = tmp_path / "out"
    assert "fix          therm metal sphcast/thermal pour 700" in (out / "in.casting").read_text()
    th = json.loads((out / "summary.json").read_text())["thermal"]
    assert 150 < th["T_min_final"] < 700 and th["fs_max"] == 0 and th["misrun"] is False
    m = meshio.read(out / "paraview" / "metal_0002.vtu")
    assert m.point_data["T"].max() <= 700 + 1e-9 and "solid_fraction" in m.point_data
    # the front's temperature is read (still liquid, above 615 + 10 C: no cold-shut candidate)
    assert th["cold_shut_below"] == 625 and 625 < th["front_T_min"] <= 700
    assert th["cold_shut_sites"] == 0
    cold_shut_detects_two_fronts_meeting(out)


def cold_shut_detects_two_fronts_meeting(out):
    """sphcast.casting.answers.cold_shut_sites on the case's own lattice with arrival fields
    made for it: two fronts from the casting's ends meeting at x = 15 mm flag the sites of
    the meeting plane when the metal arrives colder than the bound and none when warmer; one
    front crossing the casting flags nothing (its far end is not a meeting)."""
    assert (out / "geometry.npz").exists()
    from sphcast.casting.answers import Lattice, cold_shut_sites

    lat = Lattice(out)
    x = lat.sites[:, 0] / MM
    dx = lat.dx / MM
    xm = x[lat.casting][np.argmin(np.abs(x[lat.casting] - 15.0))]   # a lattice plane
    meet = np.round(1.0 - np.abs(x - xm) / 30.0, 6)                 # latest at x = xm
    cold, warm = np.full(len(x), 600.0), np.full(len(x), 700.0)
    cs = cold_shut_sites(lat, meet, cold, 625.0)
    mid = lat.casting & (np.abs(x - xm) < 0.1 * dx)
    assert cs.any() and np.array_equal(cs & lat.casting, cs)
    assert set(np.flatnonzero(cs)) <= set(np.flatnonzero(mid))
    assert not cold_shut_sites(lat, meet, warm, 625.0).any()
    assert not cold_shut_sites(lat, np.round(x / 30.0, 6), cold, 625.0).any()


def test_resolution_study(tmp_path):
    """--dx D1,D2 runs the case at each spacing (0.2 s here), writes resolution.md/.json
    with every answer and the wall time per dx, and a second call reuses the finished runs."""
    l_mould(tmp_path / "l.stl")
    (tmp_path / "case.toml").write_text(CASE.format(q=Q, tend=0.2))
    args = ("fill", "case.toml", "-o", "res", "--quiet", "--dx", "0.002,0.0018")
    p = sphcast(*args, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    res = json.loads((tmp_path / "res" / "resolution.json").read_text())
    assert [r["dx"] for r in res["rows"]] == [0.002, 0.0018]
    for r in res["rows"]:
        assert r["wall_s"] > 0 and r["answers"]["mass_balance"]["value"] == pytest.approx(1.0)
        d = tmp_path / "res" / f"dx_{r['dx'] * 1e3:g}".replace(".", "p")
        assert json.loads((d / "status.json").read_text())["state"] == "complete"
    # the finest run is within its own spread
    assert all(a["within_spread"] in (True, None) for a in res["rows"][-1]["answers"].values())
    md = (tmp_path / "res" / "resolution.md").read_text()
    assert "Made by: `sphcast fill case.toml --dx 0.002,0.0018`" in md and "| 1.8 |" in md
    logs = {f: f.stat().st_mtime for f in (tmp_path / "res").glob("dx_*/log.lammps")}
    assert len(logs) == 2
    assert sphcast(*args, cwd=tmp_path).returncode == 0
    assert {f: f.stat().st_mtime for f in logs} == logs          # nothing ran again


def test_pair_and_scaling_benchmarks_write_their_tables(tmp_path):
    """sphcast bench (the pair table) and --scaling at a toy size write well-formed
    tables (no assertion on any time: speed lives in docs/performance.md)."""
    out = tmp_path / "perf.md"
    p = sphcast_module("sphcast.verify.bench", "--n", "8", "--repeat", "1", "--steps", "2",
                       "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    text = out.read_text()
    rows = [r for r in text.splitlines() if r.startswith("| ") and "ratio" not in r
            and not r.startswith("|---")]
    assert len(rows) == 3 and rows[0].startswith("| stock")
    assert all(len(r.split("|")) == 7 and float(r.split("|")[5]) > 0 for r in rows)
    p = sphcast_module("sphcast.verify.bench", "--scaling", "--sizes", "6,8", "--repeat", "1",
                       "--steps", "2", "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    text = out.read_text()
    assert text.count("<!-- scaling -->") == 1 and "<!-- /scaling -->" in text
    sec = text.split("<!-- scaling -->")[1]
    rows = [r for r in sec.splitlines() if r.startswith("| ") and not r.startswith("| particles")]
    assert [r.split("|")[1].strip() for r in rows] == ["216", "512"]
    assert all(float(r.split("|")[4]) > 0 for r in rows) and "spread" in sec


def test_fills_benchmark_reads_a_finished_case(l_case, tmp_path):
    """sphcast bench --fills on the L case's folder: one well-formed row, the
    particle-steps from its log (no assertion on any time)."""
    _, out, s = l_case
    perf = tmp_path / "perf.md"
    p = sphcast_module("sphcast.verify.bench", "--fills", str(out), "--out", str(perf), cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    sec = perf.read_text().split("<!-- fills -->")[1]
    (row,) = [r for r in sec.splitlines() if r.startswith("| 2 |")]
    c = [x.strip() for x in row.split("|")[1:-1]]
    assert int(c[1].replace(",", "")) > 0 and int(c[4]) == 2 and float(c[5]) > 0
    assert c[7] == "n/a"                                   # no time.txt in that folder
