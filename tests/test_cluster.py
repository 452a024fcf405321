"""The CMake path for a site's LAMMPS (-DSPHCAST_LAMMPS_DIR, the site's MPI through FindMPI):
configured and built here against the headers of the LAMMPS wheel as if they were a site's
install (with the MPICH wheel's mpicxx as the site's MPI), the plugin it makes is loaded by
lmp and runs; bad settings stop the configure with an error naming the setting."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import sphcast

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def tool(name: str) -> str:
    exe = shutil.which(name, path=str(BIN)) or shutil.which(name)
    if not exe:
        pytest.fail(f"{name} not found (pip install '.[test]' installs it)")
    return exe


def wheel_lammps() -> Path:
    import lammps

    return Path(lammps.__file__).parent


def configure(build: Path, *defs: str) -> subprocess.CompletedProcess:
    return subprocess.run([tool("cmake"), "-S", str(ROOT), "-B", str(build), "-G", "Ninja",
                           f"-DCMAKE_MAKE_PROGRAM={tool('ninja')}",
                           f"-DMPI_CXX_COMPILER={tool('mpicxx')}", *defs],
                          capture_output=True, text=True, timeout=300)


def test_site_lammps_build_loads_and_runs(tmp_path):
    """The base-policy build (SPHCAST_BASE_ONLY, quick to compile) against the site path:
    lmp loads it and runs 10 steps of the hydrostatic tank (cubic, laminar, Molteni, Adami
    wall: the base policies)."""
    build = tmp_path / "build"
    p = configure(build, f"-DSPHCAST_LAMMPS_DIR={wheel_lammps()}", "-DSPHCAST_BASE_ONLY=ON",
                  "-DSPHCAST_NATIVE=OFF")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "sphcast: site LAMMPS" in p.stdout and "(smallbig)" in p.stdout
    b = subprocess.run([tool("cmake"), "--build", str(build), "--target", "sphcastplugin",
                        "-j", "2"], capture_output=True, text=True, timeout=1200)
    assert b.returncode == 0, b.stdout[-3000:] + b.stderr[-3000:]
    assert (build / "sphcastplugin.so").is_file()
    env = sphcast.lmp_env()
    env["LAMMPS_PLUGIN_PATH"] = str(build)           # this build only
    deck = ROOT / "inputs" / "hydrostatic" / "in.hydrostatic"     # cubic, laminar, Adami
    r = subprocess.run(sphcast.lmp_command() + ["-in", str(deck), "-nocite", "-log", "none",
                                                "-var", "ndx", "10", "-var", "steps", "10",
                                                "-var", "model", "adami",
                                                "-var", "diff", "molteni 0.1"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert f"Loaded 1 plugins from {build}" in r.stdout and "Loop time of" in r.stdout


@pytest.mark.parametrize("defs,words", [
    (["-DSPHCAST_LAMMPS_DIR={tmp}/no_lammps"],
     ["SPHCAST_LAMMPS_DIR={tmp}/no_lammps", "holds no LAMMPS headers"]),
    (["-DSPHCAST_LAMMPS_SIZES=huge"], ["SPHCAST_LAMMPS_SIZES=huge", "smallbig"]),
])
def test_bad_site_settings_stop_the_configure(tmp_path, defs, words):
    defs = [d.format(tmp=tmp_path) for d in defs]
    words = [w.format(tmp=tmp_path) for w in words]
    p = configure(tmp_path / "b", *defs)
    assert p.returncode != 0
    text = " ".join((p.stdout + p.stderr).split())
    for w in words:
        assert w in text, text[-2000:]
