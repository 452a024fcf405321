"""Bad case files get one clear error naming the key and the value (sphcast.casting.case and
.geometry), before anything runs; and a run that stops early is never left looking
finished: ``--resume`` completes it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from sphcast.casting.case import CaseError, load_case
from sphcast.casting.geometry import build
from test_casting import CASE, Q, VOLUME, l_mould, sphcast


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("errcase")
    l_mould(d / "l.stl")
    return d


def case_text(r=None) -> str:
    """The L mould's case (0.1 s), with one replacement (old, new) made."""
    t = CASE.format(q=Q, tend=0.1)
    return t.replace(*r) if r else t


def error_of(folder, text) -> str:
    p = folder / "case.toml"
    p.write_text(text)
    with pytest.raises(CaseError) as e:
        build(load_case(p))
    return str(e.value)


def test_a_good_case_builds(folder):
    p = folder / "case.toml"
    p.write_text(case_text())
    geo = build(load_case(p))
    assert geo.casting_volume == pytest.approx(30 * 10 * 20 * 1e-9)
    assert geo.cavity_volume == pytest.approx(VOLUME, rel=1e-6)
    assert geo.mould.n_opened > 0


@pytest.mark.parametrize("repl, message", [
    (('units = "mm"', 'units = "m"'), '[mould] units: "m" makes the mould 50 m across'),
    (("centre = [47, 5, 40]", "centre = [47, 5, 30]"), "[pour] centre: (47, 5, 30) mm is 3 mm "
     "from the mould's surface: the inlet must lie on it"),
    (("normal = [0, 0, -1]", "normal = [0, 0, 1]"), "[pour] normal: [0.0, 0.0, 1.0] points out "
     "of the mould"),
    (("size = [6, 6]", "size = [10, 6]"), "[pour] size: 6 of the inlet's 15 particles at dx = "
     "0.002 m lie outside the cavity"),
    (("box = [0, 30, 0, 10, 0, 20]", "box = [100, 130, 0, 10, 0, 20]"),
     "[mould.casting] box: lies outside the mould"),
    (("box = [0, 30, 0, 10, 0, 20]", "box = [0, 60, 0, 10, 0, 20]"),
     "[mould.casting] box: only 60 % of it lies in the mould's cavity"),
    (("dx = 0.002", "dx = 0.003"), "[run] dx: 0.003 m leaves fewer than 3 particles across the "
     "section near (45.08, 6, 14.92) mm"),
    (("dx = 0.002", "dx = 2"), "[run] dx: 2 m leaves fewer than 3 particles across the mould (0.01 m thin)"),
    (("dx = 0.002", "dxx = 0.002"), "[run] dxx: unknown key"),
    (("dx = 0.002", ""), "[run] dx: missing"),
    (("flow = 1.2e-05", ""), "[pour]: give exactly one of flow (m^3/s), velocity (m/s) or table"),
    (("flow = 1.2e-05", "flow = -1"), "[pour] flow: -1.0 must be positive"),
    (('shape = "rectangle"', 'shape = "square"'), '[pour] shape: \'square\' must be'),
    (('preset = "A356"', 'preset = "bronze"'), "[metal] preset: 'bronze' unknown"),
    (("[metal]", "[metals]"), "[metals]: unknown section"),
    (('stl = "l.stl"', 'stl = "none.stl"'), "[mould] stl: 'none.stl': no such file"),
    (("[15, 5, 18]]", "[15, 5, 30]]"), "[probes] points: top at (15, 5, 30) mm is not inside "
     "the mould"),
    (('names = ["bottom", "top"]', 'names = ["bottom", "bottom"]'), "[probes] names: "),
    (("[15, 5, 18]]", "[15, 5]]"), "[probes] points: [15, 5] must be a list of 3 numbers"),
])
def test_bad_input_names_the_key_and_value(folder, repl, message):
    text = case_text(r=repl)
    assert repl[0] in CASE.format(q=Q, tend=0.1), repl
    msg = error_of(folder, text)
    assert message in msg, msg


def test_an_open_mesh_says_how_many_edges_are_open(folder):
    import trimesh

    m = trimesh.load(folder / "l.stl")
    m.update_faces(list(range(1, len(m.faces))))       # one triangle off: 3 open edges
    m.export(folder / "open.stl")
    msg = error_of(folder, case_text(r=('stl = "l.stl"', 'stl = "open.stl"')))
    assert "[mould] stl: open.stl: mesh is not watertight (3 open edges)" in msg, msg


def test_the_cli_rejects_deck_variables_for_a_case(folder):
    (folder / "case.toml").write_text(case_text())
    p = sphcast("fill", "case.toml", "-o", "never", "-var", "dx", "0.001", cwd=folder)
    assert p.returncode == 1
    assert "-var dx 0.001: a case file takes no deck variables; set [run] dx (or --dx for dx)" \
        in p.stderr, p.stderr
    assert not (folder / "never").exists()


def test_an_interrupted_case_is_marked_and_resumes(folder):
    """Killed mid-run: status.json is not complete and there is no summary; --resume takes
    the newer restart file and finishes the case."""
    (folder / "case.toml").write_text(case_text(r=("thermo = 50", "thermo = 50\nrestart = 300")))
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    out = folder / "cut"
    proc = subprocess.Popen([sys.executable, "-m", "sphcast", "fill", "case.toml", "-o", "cut",
                             "--quiet", "--np", "1"], cwd=folder, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    t0 = time.time()
    while not (out / "restart.b").exists() and time.time() - t0 < 300 and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before its second restart file"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    st = json.loads((out / "status.json").read_text())
    assert st["state"] == "running"
    assert not (out / "summary.json").exists() and not (out / "report.md").exists()
    p = sphcast("fill", "case.toml", "-o", "cut", "--quiet", "--np", "1", "--resume", cwd=folder)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "resuming" in p.stderr
    assert json.loads((out / "status.json").read_text())["state"] == "complete"
    s = json.loads((out / "summary.json").read_text())
    assert s["final_time"] >= 0.1


def test_transform_rotates_the_mould_into_place(folder):
    """An STL stored lying on its side (rotated +90 degrees about x) with transform rotate =
    [-90, 0, 0] gives the same mould as the upright one."""
    import trimesh

    m = trimesh.load(folder / "l.stl")
    m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    m.export(folder / "l_side.stl")
    p = folder / "case.toml"
    p.write_text(case_text())
    a = build(load_case(p))
    p.write_text(case_text(r=('stl = "l.stl"', 'stl = "l_side.stl"\ntransform = {rotate = '
                              '[-90, 0, 0]}')))
    b = build(load_case(p))
    assert (a.mould.n_wall, a.mould.n_capacity, a.mould.n_opened) == \
        (b.mould.n_wall, b.mould.n_capacity, b.mould.n_opened)
    assert int(a.casting_site.sum()) == int(b.casting_site.sum()) == 750


def test_casting_as_an_stl_and_a_disc_inlet(folder):
    """The casting given as a second STL (the box) selects the same sites as the box; a disc
    inlet on the sprue's top opens the wall within its circle only."""
    import trimesh

    trimesh.creation.box(bounds=[[0, 0, 0], [30, 10, 20]]).export(folder / "cast.stl")
    p = folder / "case.toml"
    p.write_text(case_text(r=("box = [0, 30, 0, 10, 0, 20]", 'stl = "cast.stl"')))
    a = build(load_case(p))
    assert int(a.casting_site.sum()) == 750 and a.casting_volume == pytest.approx(6e-6)
    p.write_text(case_text(r=('shape = "rectangle"\nsize = [6, 6]', 'shape = "disc"\n'
                              'diameter = 5')))
    b = build(load_case(p))
    from sphcast.casting.geometry import inlet_points

    assert len(inlet_points(b.case)) == 4 and 0 < b.mould.n_opened < a.mould.n_opened
    assert b.inlet_area == pytest.approx(np.pi * 0.0025**2)


def test_pour_rates_in_the_deck(folder, tmp_path):
    """velocity, a falling head and a table give the deck's inlet the rate the case asks:
    the table as a piecewise-linear expression of time (checked at its rows and between)."""
    from sphcast.casting.deck import table_expression, write_deck

    p = folder / "case.toml"
    decks = {}
    (folder / "pour.csv").write_text("# t Q\n0, 0\n0.1, 2e-5\n0.5 1e-5\n")
    for name, r in {"velocity": ("flow = 1.2e-05", "velocity = 0.4"),
                    "head": ("flow = 1.2e-05", "flow = 1.2e-05\nhead = 60"),
                    "table": ("flow = 1.2e-05", 'table = "pour.csv"')}.items():
        p.write_text(case_text(r=r))
        geo = build(load_case(p))
        (tmp_path / name).mkdir()
        decks[name] = write_deck(geo, tmp_path / name, "test").read_text()
    assert "shape rect 0.047 0.005 0.039 0 0 -1 0.006 0.006 velocity 0.4" in decks["velocity"]
    assert "variable     qhead equal 1.2e-05*sqrt((1.0-v_hfrac)*(v_hfrac<1.0))" in decks["head"]
    # hm/Hb: the casting's fill fraction x its 20 mm height over the 60 mm head
    assert "/${Vcast}*0.02/0.06" in decks["head"] and "flow v_qhead" in decks["head"]
    assert "flow v_qtab" in decks["table"]
    expr = table_expression([(0, 0), (0.1, 2e-5), (0.5, 1e-5)])
    for t, q in ((0, 0), (0.05, 1e-5), (0.1, 2e-5), (0.3, 1.5e-5), (0.5, 1e-5), (2.0, 1e-5)):
        assert eval(expr.replace("time", repr(float(t)))) == pytest.approx(q, abs=1e-18), t
