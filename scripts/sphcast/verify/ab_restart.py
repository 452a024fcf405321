"""A/B timing of plugin builds on a restart of the plate fill.

    sphcast ab-restart RUNDIR old=/path/a/sphcastplugin.so,new=/path/b/sphcastplugin.so \
        [--steps 100] [--repeat 4] [--np 1] [--restart restart.a]

RUNDIR is an output folder of ``sphcast fill inputs/casting/plate -var dx 0.001`` (its
restart file, data and cavity.region). Each build runs through the ``lammps`` Python module
with ``SPHCAST_PLUGIN_DIR`` pointing at a folder that holds it as ``sphcastplugin.so``
(importing ``lammps`` puts the ``lammps.plugins`` entry point, which reads that variable, on
``LAMMPS_PLUGIN_PATH``; a ``plugin load`` after that would be ignored), the builds are
alternated (the order rotated every repeat) so the machine's noise hits them alike, and the
medians of LAMMPS' Pair, Neigh, Comm and Modify sections are printed. Every run writes its
final x, v, rho with 17 digits; the script says whether the builds' final states are
identical to the bit. The deck is the plate deck's sphcast setup (guard yes, reinit every 5).
"""

from __future__ import annotations

import argparse
import filecmp
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

DECK = """units si
atom_style sph
atom_modify map array
boundary f f f
read_restart {restart}
fix nrm all property/atom d2_normal 3
include {run}/cavity.region
variable h equal 1.2*{dx}
pair_style sphcast kernel cubic diffusion molteni 0.1
pair_coeff * * 2371 10 1.6e-3 ${{h}}
neighbor {dx} bin
neigh_modify every 1 delay 0 check yes exclude group wall wall
fix grav metal gravity 9.81 vector 0 0 -1
fix int metal sphcast/integrate dt/cfl 0.25 reinit 0.02 reinit/floor 0.99 reinit/every 5
fix wallbc wall sphcast/wall metal model adami normals normal guard yes
fix pour metal sphcast/inlet 1 dx {dx} shape rect 0.111 0.003 $(0.090-0.5*{dx}) 0 0 -1 0.01 0.01 flow 1.6e-5 until/volume 3.6072e-5 buffer 3
compute fill metal sphcast/fill 3.6072e-5 region cavity wall wall vcrit 0.5
thermo_style custom step time dt atoms c_fill[1] cpu
thermo 100
run {steps}
compute rr all property/atom rho
run 0 post no
write_dump all custom {dump} id x y z vx vy vz c_rr modify sort id format float %.17g
"""

RUNNER = """
import sphcast
sphcast.load_mpi()
import lammps
l = lammps.lammps(cmdargs=['-log', {log!r}, '-screen', 'none'])
l.file({deck!r})
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("builds", help="name=path.so,name2=path2.so")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=4)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--restart", default="restart.a")
    ap.add_argument("--dx", type=float, default=0.001)
    a = ap.parse_args(argv)
    builds = dict(b.split("=", 1) for b in a.builds.split(","))
    tmp = Path(tempfile.mkdtemp(prefix="sphcast_ab_"))
    res: dict[str, dict[str, list[float]]] = {k: {} for k in builds}
    dirs = {}
    for name, so in builds.items():    # each build as <tmp>/<name>/sphcastplugin.so
        d = tmp / name
        d.mkdir()
        (d / "sphcastplugin.so").symlink_to(Path(so).resolve())
        dirs[name] = d
    mpi = [str(Path(sys.executable).parent / "mpiexec"), "-np", str(a.np)] if a.np > 1 else []
    for r in range(a.repeat):
        items = list(builds.items())
        items = items[r % len(items):] + items[: r % len(items)]
        for name, so in items:
            deck = tmp / f"in.{name}"
            deck.write_text(DECK.format(restart=a.run / a.restart, run=a.run, dx=a.dx,
                                        steps=a.steps, dump=tmp / f"{name}.dump"))
            log = tmp / f"{name}.{r}.log"
            code = RUNNER.format(log=str(log), deck=str(deck))
            env = dict(os.environ, LAMMPS_PLUGIN_PATH="", SPHCAST_PLUGIN_DIR=str(dirs[name]))
            subprocess.run(mpi + [sys.executable, "-c", code], check=True, env=env)
            txt = log.read_text()
            if f"Loaded 1 plugins from {dirs[name]}" not in txt:
                raise SystemExit(f"build {name}: {so} was not the plugin loaded (see {log})")
            for sec in ("Pair", "Neigh", "Comm", "Modify"):
                m = re.findall(rf"^{sec}\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.eE+-]+)", txt, re.M)
                res[name].setdefault(sec, []).append(float(m[0]))
    for name in builds:
        print(name, " ".join(f"{s} {statistics.median(v):.3f}" for s, v in res[name].items()),
              "| Pair each:", " ".join(f"{t:.2f}" for t in res[name]["Pair"]))
    names = list(builds)
    same = all(filecmp.cmp(tmp / f"{names[0]}.dump", tmp / f"{n}.dump", shallow=False)
               for n in names[1:])
    print("final states identical to the bit" if same else "final states DIFFER")
    return 0


if __name__ == "__main__":
    sys.exit(main())
