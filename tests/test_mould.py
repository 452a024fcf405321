"""sphcast mould / plate-stl: wall particles and normals from a cavity mesh, the plate cavity."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")

import sphcast  # noqa: E402
from sphcast.casting import plate  # noqa: E402
from sphcast.cli import main as cli  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MM = 1e-3
BOX_MM = (20.0, 10.0, 8.0)


def read_mould(path: Path) -> dict[str, np.ndarray]:
    """The Atoms (# sph) and Normals sections of a data file, rows sorted by id."""
    lines = Path(path).read_text().splitlines()
    header = {}
    for s in lines[1:]:
        w = s.split("#")[0].split()
        if len(w) == 2 and w[1] == "atoms":
            header["natoms"] = int(w[0])
        if len(w) == 4 and w[2].endswith("lo"):
            header[w[2]] = (float(w[0]), float(w[1]))
        if s.startswith("Masses"):
            break
    ia = lines.index("Atoms # sph")
    inr = lines.index("Normals")
    n = header["natoms"]
    atoms = np.array([s.split() for s in lines[ia + 2:ia + 2 + n]], dtype=float)
    nrm = np.array([s.split() for s in lines[inr + 2:inr + 2 + n]], dtype=float)
    assert len(atoms) == n and len(nrm) == n
    atoms = atoms[np.argsort(atoms[:, 0])]
    nrm = nrm[np.argsort(nrm[:, 0])]
    assert np.array_equal(atoms[:, 0], nrm[:, 0])
    return {"id": atoms[:, 0].astype(int), "type": atoms[:, 1].astype(int),
            "rho": atoms[:, 2], "esph": atoms[:, 3], "cv": atoms[:, 4],
            "x": atoms[:, 5:8], "n": nrm[:, 1:4], **header}


def new_lammps():
    """Real LAMMPS; with the plugin when this sphcast has it built (stock SPH otherwise)."""
    if os.path.exists(sphcast.plugin_path()):
        return sphcast.lammps()
    sphcast.load_mpi()
    import lammps

    return lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])


def run_cli(args: list[str]) -> subprocess.CompletedProcess:
    """`sphcast ...` as a separate process, with this test's sphcast package."""
    env = dict(os.environ)
    pkg_parent = str(Path(sphcast.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([pkg_parent, env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "sphcast.cli", *args], env=env,
                          capture_output=True, text=True, timeout=120)


def box_stl(tmp_path: Path) -> Path:
    m = trimesh.creation.box(extents=np.array(BOX_MM) * MM)
    p = tmp_path / "box.stl"
    m.export(str(p))
    return p


def shell_count(n: np.ndarray, layers: int) -> int:
    """Sites of a full `layers`-thick shell around an n[0] x n[1] x n[2] block of sites."""
    return int(np.prod(n + 2 * layers) - np.prod(n))


# --------------------------------------------------------------------------- (a) a box

@pytest.mark.parametrize("layers", [3, 4])
def test_box_counts_normals(tmp_path, capsys, layers):
    stl = box_stl(tmp_path)
    out = tmp_path / "box.mould"
    dx = 1.0 * MM
    lo, hi = -np.array(BOX_MM) / 2 * MM, np.array(BOX_MM) / 2 * MM
    big = [-1, 1, -1, 1, -1, 1]
    rc = cli(["mould", str(stl), "--dx", str(dx), "--layers", str(layers), "-o", str(out),
              "--fluid", *map(str, big)])
    assert rc == 0
    printed = capsys.readouterr().out
    d = read_mould(out)
    n_sites = np.rint((hi - lo) / dx).astype(int)          # 20 x 10 x 8 interior sites
    wall, fluid = d["type"] == 2, d["type"] == 1
    assert wall.sum() == shell_count(n_sites, layers)     # 4224 for 3 layers
    assert fluid.sum() == np.prod(n_sites)                # 1600
    assert f"{wall.sum()} wall" in printed and f"{fluid.sum()} fluid" in printed
    assert np.all(d["rho"] == 2371.0) and np.all(d["esph"] == 0) and np.all(d["cv"] == 1)

    # lattice: sites at bbox-min + (i + 0.5) dx; fluid strictly inside, wall outside
    x = d["x"]
    frac = (x - lo) / dx - 0.5
    assert np.allclose(frac, np.rint(frac), atol=1e-6)
    xf, xw, nw = x[fluid], x[wall], d["n"][wall]
    assert np.all((xf > lo) & (xf < hi))
    assert not np.any(np.all((xw > lo) & (xw < hi), axis=1))
    cheb = np.max(np.maximum(lo - xw, xw - hi), axis=1) / dx
    assert cheb.max() < layers and cheb.min() > 0          # within `layers` steps

    # normals: fluid 0; wall unit, into the cavity, = closest-point direction
    assert np.all(d["n"][fluid] == 0.0)
    assert np.allclose(np.linalg.norm(nw, axis=1), 1.0, atol=1e-9)
    p = np.clip(xw, lo, hi)                                # nearest point of the box
    v = p - xw
    assert np.all(np.einsum("ij,ij->i", nw, v) > 0)
    assert np.allclose(nw, v / np.linalg.norm(v, axis=1)[:, None], atol=1e-9)
    outside_axes = ((xw < lo) | (xw > hi)).sum(axis=1)
    face = outside_axes == 1
    assert face.sum() == 2 * layers * (n_sites[0] * n_sites[1] + n_sites[1] * n_sites[2]
                                       + n_sites[0] * n_sites[2])
    expect = np.where(xw[face] < lo, 1.0, np.where(xw[face] > hi, -1.0, 0.0))
    assert np.array_equal(nw[face], expect)               # exactly the face normal

    if layers != 3:
        return
    # real LAMMPS reads it, with the normals into fix property/atom
    l = new_lammps()
    for c in ["units si", "atom_style sph", "fix nrm all property/atom d2_normal 3",
              f"read_data {out} fix nrm NULL Normals"]:
        l.command(c)
    assert l.get_natoms() == len(d["id"])
    got = np.array(l.gather("d2_normal", 1, 3)).reshape(-1, 3)   # by atom ID
    k = int(np.flatnonzero(wall)[np.flatnonzero(outside_axes == 3)[0]])  # a corner one
    vk = np.clip(x[k], lo, hi) - x[k]
    assert np.allclose(got[k], vk / np.linalg.norm(vk), atol=1e-9)
    assert np.allclose(got[k], d["n"][k], atol=1e-10)
    assert np.allclose(got, d["n"], atol=1e-10)
    types = np.array(l.gather_atoms("type", 0, 1))
    assert np.array_equal(types, d["type"])
    l.close()


def test_box_partial_fluid(tmp_path, capsys):
    stl = box_stl(tmp_path)
    out = tmp_path / "half.mould"
    # the lower half of the box (z < 0): 20 x 10 x 4 sites
    assert cli(["mould", str(stl), "--dx", "0.001", "-o", str(out),
                "--fluid", "-1", "1", "-1", "1", "-1", "0"]) == 0
    d = read_mould(out)
    assert (d["type"] == 1).sum() == 20 * 10 * 4
    assert (d["type"] == 2).sum() == shell_count(np.array([20, 10, 8]), 3)
    assert "fluid capacity 1600 sites" in capsys.readouterr().out


def test_sites_on_the_surface():
    """A face through a row of lattice sites: those sites are wall, normal -face normal."""
    from sphcast.casting.mould import build_mould

    def box(lo, hi):
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        b = trimesh.creation.box(extents=hi - lo)
        b.apply_translation((lo + hi) / 2)
        return b

    # an L: 20 x 10 x 8 plus a 5.5 x 6 x 8 arm whose +x face (x = 10.5) holds sites
    m = trimesh.boolean.union([box((0, 0, 0), (20, 10, 8)), box((5, 9, 0), (10.5, 15, 8))],
                              engine="manifold")
    mo = build_mould(m, 1.0, 3, fluid_box=(-99, 99, -99, 99, -99, 99))
    assert mo.n_capacity == mo.n_fluid == 20 * 10 * 8 + 5 * 5 * 8
    x, w = mo.x, mo.type == 2
    on = ((np.abs(x[:, 0] - 10.5) < 1e-12) & (x[:, 1] > 10) & (x[:, 1] < 15)
          & (x[:, 2] > 0) & (x[:, 2] < 8))
    assert on.sum() == 5 * 8 == mo.n_on_surface and np.all(w[on])
    assert np.array_equal(mo.normal[on], np.tile([-1.0, 0.0, 0.0], (on.sum(), 1)))


# --------------------------------------------------------------------------- (b) errors

def _one_error_line(p: subprocess.CompletedProcess, path: Path) -> str:
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith(f"sphcast mould: error: {path}: "), lines[0]
    return lines[0]


def test_open_mesh_error(tmp_path):
    m = trimesh.creation.box(extents=np.array(BOX_MM) * MM)
    m.update_faces(m.face_normals[:, 0] < 0.5)             # drop the +x face (2 triangles)
    stl = tmp_path / "open.stl"
    m.export(str(stl))
    out = tmp_path / "open.mould"
    line = _one_error_line(run_cli(["mould", str(stl), "--dx", "0.001", "-o", str(out)]), stl)
    assert "mesh is not watertight (4 open edges)" in line
    assert not out.exists()


@pytest.mark.parametrize("content", [b"this is not a mesh\n", bytes(range(256)) * 3, None])
def test_unreadable_error(tmp_path, content):
    stl = tmp_path / "bad.stl"
    if content is not None:
        stl.write_bytes(content)
    out = tmp_path / "bad.mould"
    line = _one_error_line(run_cli(["mould", str(stl), "--dx", "0.001", "-o", str(out)]), stl)
    assert ("cannot read mesh" in line) if content is not None else ("no such file" in line)
    assert not out.exists()


def test_bad_arguments(tmp_path, capsys):
    stl = box_stl(tmp_path)
    out = tmp_path / "x.mould"
    assert cli(["mould", str(stl), "--dx", "0", "-o", str(out)]) != 0
    assert cli(["mould", str(stl), "--dx", "0.001", "--layers", "0", "-o", str(out)]) != 0
    assert cli(["mould", str(stl), "--dx", "0.001", "-o", str(out),
                "--fluid", "1", "0", "0", "1", "0", "1"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(s.startswith(f"sphcast mould: error: {stl}: ") for s in err)
    assert not out.exists()


# --------------------------------------------------------------------------- (c) the plate

def _named_volume_mm3(d: dict) -> float:
    """Plate + ingate + runner + sprue from the named dimensions (disjoint parts)."""
    plate_v = d["plate_width"] * d["plate_height"] * d["plate_thickness"]
    gate_v = d["gate_width"] * d["gate_thickness"] * d["gate_height"]
    runner_len = d["plate_width"] / 2 + d["gate_width"] / 2 + d["sprue_gap"]
    runner_v = runner_len * d["runner_height"] * d["runner_thickness"]
    sprue_v = d["sprue_width"] * d["sprue_depth"] * d["sprue_height"]
    return plate_v + gate_v + runner_v + sprue_v


def test_plate_geometry(tmp_path, capsys):
    mesh = plate.make_plate()
    assert mesh.is_watertight and mesh.is_winding_consistent
    v = _named_volume_mm3(plate.DEFAULTS)
    assert abs(mesh.volume / MM**3 - v) < 0.01 * v
    assert 30_000 < v < 37_000                             # about 36,000 particles at 1 mm
    assert np.allclose(mesh.bounds / MM, [[0, -2, 0], [116, 8, 90]])
    inl = plate.inlet_patch()
    assert np.allclose(inl["centre"], (0.111, 0.003, 0.090))
    assert np.allclose(inl["size"], (0.010, 0.010)) and inl["normal"] == (0.0, 0.0, 1.0)
    assert abs(inl["cavity_volume"] - v * MM**3) < 1e-12
    # a named dimension changes the mesh
    taller = plate.make_plate(plate_height=50)
    d = dict(plate.DEFAULTS, plate_height=50)
    assert abs(taller.volume / MM**3 - _named_volume_mm3(d)) < 0.01 * _named_volume_mm3(d)
    with pytest.raises(ValueError):
        plate.make_plate(plate_widht=90)

    # plate-stl writes the same mesh (metres); the shipped inputs/casting/plate/plate.stl too
    stl = tmp_path / "plate.stl"
    assert cli(["plate-stl", "-o", str(stl)]) == 0
    assert "36072.0 mm^3" in capsys.readouterr().out
    for p in (stl, ROOT / "inputs" / "casting" / "plate" / "plate.stl"):
        m = trimesh.load(str(p), force="mesh")
        assert m.is_watertight
        assert abs(m.volume - mesh.volume) < 1e-6 * mesh.volume
        assert np.allclose(m.bounds, mesh.bounds, atol=1e-7)


def test_plate_mould(tmp_path, capsys):
    stl = tmp_path / "plate.stl"
    plate.make_plate().export(str(stl))
    out = tmp_path / "plate.mould"
    dx = 2 * MM
    assert cli(["mould", str(stl), "--dx", str(dx), "--layers", "3", "-o", str(out),
                "--fluid", "-1", "1", "-1", "1", "-1", "1"]) == 0
    capsys.readouterr()
    d = read_mould(out)
    wall, fluid = d["type"] == 2, d["type"] == 1
    # every dimension is a multiple of 2 mm: one site per 2 mm cube of metal
    assert fluid.sum() == round(_named_volume_mm3(plate.DEFAULTS) / 8.0)
    mesh = trimesh.load(str(stl), force="mesh")
    xw, nw = d["x"][wall], d["n"][wall]
    assert np.allclose(np.linalg.norm(nw, axis=1), 1.0, atol=1e-9)
    assert not mesh.contains(xw).any()
    _, dist, _ = trimesh.proximity.closest_point(mesh, xw)
    assert dist.max() <= 3 * dx * np.sqrt(3) + 1e-9
    # half a spacing beyond the closest surface point along n lies inside the cavity
    probe = xw + (dist + 0.5 * dx)[:, None] * nw
    assert mesh.contains(probe).mean() >= 0.99
    # the first layer: x + 0.5 dx n is inside or on the surface
    first = dist <= 0.5 * dx + 1e-9
    assert first.sum() > 0
    sd = trimesh.proximity.signed_distance(mesh, xw[first] + 0.5 * dx * nw[first])
    assert (sd >= -1e-6 * dx).mean() >= 0.99
