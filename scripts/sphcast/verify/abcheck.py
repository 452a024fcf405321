"""Two plugin builds, the same answers: the paper's plate over its first 0.4 s (dx = 2 mm,
through its case file's deck) and the Martin & Moyce dam break at a/dx = 20, run with each
build; every dump frame compared (x, v, rho) to a relative 1e-12.

    sphcast ab-check OLD_DIR NEW_DIR [--plate-time 0.4] [--dambreak-steps 4000] [--np 1]

Each DIR holds a ``sphcastplugin.so`` (a build folder, or ``sphcast plugin-dir`` of an
installed copy). The builds are selected with ``SPHCAST_PLUGIN_DIR`` and the log is checked
to name the build that was loaded. Exit status 0 when every frame agrees, 1 otherwise.
Use it before and after a change that must change no answer (a refactor, a speed-up).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .. import lmp_command, lmp_env, mpirun
from ..io import find_input as find_deck
from ..io import read_dump

FIELDS = ("x", "y", "z", "vx", "vy", "vz")


def run_lmp(plugin: Path, args: list[str], cwd: Path, log: Path, nranks: int) -> None:
    env = lmp_env()
    env["LAMMPS_PLUGIN_PATH"] = str(plugin)    # this build only
    cmd = lmp_command() + args + ["-log", str(log), "-screen", "none", "-nocite"]
    if nranks > 1:
        cmd = [mpirun(), "-np", str(nranks)] + cmd
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if p.returncode:
        raise SystemExit(f"sphcast ab-check: the run with {plugin} failed (see {log}):\n"
                         + p.stdout[-1500:] + p.stderr[-1500:])
    if f"Loaded 1 plugins from {plugin}" not in log.read_text():
        raise SystemExit(f"sphcast ab-check: {plugin}/sphcastplugin.so was not the plugin "
                         f"loaded (see {log})")


def compare(a_files: list[Path], b_dir: Path, rho: str) -> tuple[int, float]:
    """(frames compared, largest relative difference) of each frame against b_dir's."""
    worst, n = 0.0, 0
    for fa in a_files:
        fb = b_dir / fa.name
        if not fb.exists():
            raise SystemExit(f"sphcast ab-check: {fb} is missing (the builds ran differently)")
        a, b = read_dump(fa, sort=True), read_dump(fb, sort=True)
        if a["natoms"] != b["natoms"]:
            return n, float("inf")
        n += 1
        if a["natoms"] == 0:
            continue
        for k in FIELDS + (rho,):
            scale = max(np.abs(a[k]).max(), np.abs(b[k]).max(), 1e-300)
            worst = max(worst, float(np.abs(a[k] - b[k]).max() / scale))
    return n, worst


def plate(dirs: dict[str, Path], tmp: Path, t_end: float, nranks: int) -> tuple[int, float]:
    from ..casting.case import load_case
    from ..casting.run import prepare

    case = load_case(find_deck("casting/plate") / "case.toml")
    prep = tmp / "plate"
    prepare(case, prep)
    dt = 5.2e-5                         # about the CFL step at dx = 2 mm, c0 = 10 m/s
    nsteps = int(t_end / dt)
    outs = {}
    for name, d in dirs.items():
        out = tmp / f"plate_{name}"
        run_lmp(d, ["-in", str(prep / "in.casting"), "-var", "out", str(out),
                    "-var", "nsteps", str(nsteps)], prep, tmp / f"plate_{name}.log", nranks)
        outs[name] = out
    a, b = outs.values()
    return compare(sorted(a.glob("metal.*.dump")), b, "c_rho")


def dambreak(dirs: dict[str, Path], tmp: Path, steps: int, nranks: int) -> tuple[int, float]:
    deck = find_deck("dambreak/in.dambreak")
    outs = {}
    for name, d in dirs.items():
        out = tmp / f"dam_{name}"
        out.mkdir()
        run_lmp(d, ["-in", str(deck), "-var", "ndx", "20", "-var", "steps", str(steps),
                    "-var", "dump", "frames", "-var", "dumpevery", str(max(steps // 4, 1)),
                    "-var", "out", "front"], out, tmp / f"dam_{name}.log", nranks)
        outs[name] = out
    a, b = outs.values()
    # one dump file with several frames: split it into frames first
    from ..io import read_dump_frames

    worst, n = 0.0, 0
    fa, fb = (read_dump_frames(o / "frames", sort=True) for o in (a, b))
    if len(fa) != len(fb):
        return 0, float("inf")
    for x, y in zip(fa, fb):
        for k in FIELDS:
            scale = max(np.abs(x[k]).max(), np.abs(y[k]).max(), 1e-300)
            worst = max(worst, float(np.abs(x[k] - y[k]).max() / scale))
        n += 1
    return n, worst


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="sphcast ab-check", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old", type=Path, help="folder with the first build's sphcastplugin.so")
    ap.add_argument("new", type=Path, help="folder with the second build's sphcastplugin.so")
    ap.add_argument("--plate-time", type=float, default=0.4, help="simulated time of the plate (s)")
    ap.add_argument("--dambreak-steps", type=int, default=4000,
                    help="steps of the dam break (it stops at T = 3.4 if that comes first)")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks of every run")
    ap.add_argument("--rtol", type=float, default=1e-12, help="largest relative difference")
    a = ap.parse_args(argv)
    dirs = {}
    for name, d in (("old", a.old), ("new", a.new)):
        d = d.resolve()
        if not (d / "sphcastplugin.so").is_file():
            ap.error(f"{d} holds no sphcastplugin.so")
        dirs[name] = d
    ok = True
    with tempfile.TemporaryDirectory(prefix="sphcast-ab-") as t:
        tmp = Path(t)
        for label, (n, worst) in (
                (f"plate, first {a.plate_time:g} s, dx = 2 mm", plate(dirs, tmp, a.plate_time, a.np)),
                (f"dam break, a/dx = 20, {a.dambreak_steps} steps",
                 dambreak(dirs, tmp, a.dambreak_steps, a.np))):
            good = n > 0 and worst <= a.rtol
            ok &= good
            print(f"{label}: {n} frames, largest relative difference {worst:.3g} "
                  f"({'same' if good else 'DIFFERENT'} to {a.rtol:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
