"""The installed plugin: plain lmp (through the lammps.plugins entry point) and
sphcast.lammps() both see every sphcast style."""

import subprocess

import sphcast

STYLES = ["pair style plugin sphcast", "fix style plugin sphcast/integrate",
          "fix style plugin sphcast/wall", "fix style plugin sphcast/surface",
          "fix style plugin sphcast/inlet", "fix style plugin sphcast/thermal",
          "compute style plugin sphcast/fill"]


def test_plain_lmp_loads_the_plugin_without_plugin_load(tmp_path):
    """The README's `lmp` (the lammps wheel's launcher) auto-loads sphcast."""
    import shutil
    import sys
    from pathlib import Path

    exe = Path(sys.executable).parent / "lmp"
    lmp = str(exe) if exe.exists() else shutil.which("lmp")
    p = subprocess.run([lmp, "-nocite", "-log", "none"], input="plugin list\n", text=True,
                       capture_output=True, cwd=tmp_path, timeout=120)
    assert p.returncode == 0, p.stderr
    for s in STYLES:
        assert s in p.stdout


def test_python_module_instance_has_the_styles():
    l = sphcast.lammps()
    for style, name in (("pair", "sphcast"), ("fix", "sphcast/integrate"), ("fix", "sphcast/wall"),
                        ("fix", "sphcast/surface"), ("fix", "sphcast/inlet"),
                        ("fix", "sphcast/thermal"), ("compute", "sphcast/fill")):
        assert l.has_style(style, name)
    l.close()
