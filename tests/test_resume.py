"""Nothing lost: an interrupted fill continues with ``sphcast fill CASE --resume`` from the
newest of its restart files (restart.a / restart.b, every ``rsteps`` steps; 70 here, so that the stop falls between two) and ends in the
same state as the run that was never stopped. The plate at dx = 2 mm for 0.03 s (about 500
steps, 1 rank): one run straight through; another stopped at 0.015 s (between two restart
files), then resumed from the newer. Checked: the final positions, velocities and
densities by atom ID agree to 1e-12, the atom count is the same, fill.txt read back gives the
same rows (the stopped run's rows after the restart step are superseded by the resumed
ones); the stopped run's log is kept and the resumed deck read the restart file."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np

from conftest import ROOT, gather, lmp

from sphcast.casting import fill as fillmod

CASE = str(ROOT / "inputs" / "casting" / "plate" / "in.plate")   # the deck (the folder is its case.toml)
COMMON = ["-var", "dx", "0.002", "-var", "rsteps", "70", "-var", "dump", "1",
          "--no-pictures", "--quiet"]


def _fill(out, *extra):
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    cmd = [sys.executable, "-m", "sphcast", "fill", CASE, "-o", str(out), *COMMON, *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT, timeout=900)
    assert p.returncode == 0, p.stderr[-3000:]
    return p.stderr


def _final(out):
    l = lmp()
    l.command(f"read_restart {out / 'restart.end'}")
    ids = np.array(l.gather_atoms("id", 0, 1))
    st = [gather(l, "x", 3), gather(l, "v", 3), gather(l, "rho", 1)]
    step = int(l.get_thermo("step"))
    l.close()
    return ids, st, step


def test_fill_resumes_from_its_restart_files(tmp_path):
    a, b = tmp_path / "straight", tmp_path / "stopped"
    _fill(a, "-var", "tend", "0.03")
    _fill(b, "-var", "tend", "0.015")
    _, _, stop_step = _final(b)
    err = _fill(b, "-var", "tend", "0.03", "--resume")
    m = re.search(r"resuming from (\S+) \(step (\d+)\)", err)
    assert m, err[-2000:]
    rstep = int(m.group(2))
    # the newer restart file, and the resumed run redid the steps after it
    assert rstep % 70 == 0 and stop_step - 70 <= rstep < stop_step

    # the deck did read the restart file, and the stopped run's log was kept (appended to)
    screen = (b / "screen.txt").read_text()
    assert "Reading restart file" in screen
    assert (b / "log.lammps").read_text().count("Loop time") >= 2
    st = fillmod._step_time_table(b)
    assert st[0, 0] == 0 and st[-1, 0] > stop_step    # both runs in one log

    ida, sa, stepa = _final(a)
    idb, sb, stepb = _final(b)
    assert stepa == stepb and np.array_equal(ida, idb)
    for p, q in zip(sa, sb):
        assert np.abs(p - q).max() <= 1e-12 * max(np.abs(p).max(), 1e-30)
    fa, fb = fillmod.read_fill(a), fillmod.read_fill(b)
    assert fa.shape == fb.shape and fa[-1, 7] > fa[0, 7]    # metal poured in meanwhile
    assert np.allclose(fa, fb, rtol=1e-6, atol=0)
