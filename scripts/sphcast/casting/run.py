"""Preparing, running and resuming a casting case (``sphcast fill CASE.toml``).

The output folder's ``status.json`` says where a case stands: ``prepared``, ``running``,
``interrupted`` / ``failed`` (with the reason), ``ran`` (LAMMPS finished, the answers not
made yet) or ``complete``. Only a complete folder has ``summary.json`` and ``report.md``;
``--resume`` continues an interrupted one from the newer of its restart files (or, after
``ran``, makes the answers).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ..io import write_atomic
from .case import Case, CaseError, load_case
from .deck import write_deck, write_mould_files
from .geometry import Geometry, build, ideal_fill_time, sound_speed


def status(out: Path) -> dict:
    p = Path(out) / "status.json"
    return json.loads(p.read_text()) if p.exists() else {}


def set_status(out: Path, state: str, **info) -> None:
    s = status(out)
    s.update(info)
    s["state"] = state
    s["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    write_atomic(Path(out) / "status.json", json.dumps(s, indent=1) + "\n")


def save_geometry(geo: Geometry, out: Path) -> None:
    """geometry.npz: what the answers need of the lattice (origin, dx, the interior sites and
    which are the casting's), so that they never rebuild the mould."""
    m = geo.mould
    tmp = out / "geometry.tmp.npz"
    np.savez_compressed(tmp, origin=m.origin, dx=m.dx, interior_ijk=m.interior_ijk,
                        casting_site=geo.casting_site, cavity_volume=geo.cavity_volume,
                        casting_volume=geo.casting_volume, gravity=np.asarray(geo.case.gravity),
                        scale=geo.case.scale)
    os.replace(tmp, out / "geometry.npz")


def prepare(case: Case, out: Path, command: str | None = None) -> Geometry:
    """Check the case, write the mould, the deck and geometry.npz into ``out``."""
    geo = build(case)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").unlink(missing_ok=True)
    (out / "report.md").unlink(missing_ok=True)
    write_mould_files(geo, out)
    save_geometry(geo, out)
    shutil.copyfile(case.path, out / "case.toml")
    write_deck(geo, out, f"the case {case.path.name}, {case.stl.name}, dx = {case.dx:g} m")
    c0, why = sound_speed(geo)
    from ..io import public_path

    meta = {"case": case.path.parent.name + "/" + case.path.name, "units": case.units,
            "vcrit": case.metal["vcrit"], "rho0": case.metal["density"], "c0": c0,
            "ideal_fill_time": ideal_fill_time(geo), "end_full": case.end_full,
            "fs_stop": (case.thermal or {}).get("stop"), "date": time.strftime("%Y-%m-%d"),
            "liquidus": case.metal.get("liquidus") if case.thermal else None,
            "cold_shut_margin": (case.thermal or {}).get("cold_shut_margin"),
            "command": command or f"sphcast fill {public_path(case.path)}",
            "probes": [{"name": n, "at": list(p)} for n, p in case.probes]}
    from .deck import opening_box

    ob = opening_box(geo)
    if ob:
        g = 0.5 * case.dx   # the region's pad
        meta["opening"] = [(ob[0][0] - g).tolist(), (ob[0][1] + g).tolist()]
    write_atomic(out / "meta.json", json.dumps(meta, indent=1) + "\n")
    set_status(out, "prepared", case=str(case.path.name), dx=case.dx, c0=c0, c0_reason=why,
               wall_particles=geo.mould.n_wall, capacity=geo.mould.n_capacity,
               cavity_volume=geo.cavity_volume, casting_volume=geo.casting_volume,
               ideal_fill_time=ideal_fill_time(geo))
    return geo


def mpirun() -> str:
    from .. import mpirun as find

    try:
        return find()
    except FileNotFoundError as e:
        raise CaseError(f"[run] np: more than one rank needs mpirun: {e}") from None


def run_lammps(deck: Path, out: Path, variables: dict, launcher: list[str] | None = None,
               progress: bool = True, append: bool = False) -> int:
    """Run a deck under lmp (``launcher``, e.g. ``[mpirun, -np, N]``, in front), its screen
    copied to ``out/screen.txt`` (appended to when ``append``: a resumed run), and its log
    to ``out/log.lammps`` (none when ``append``: a resumed run logs only from the deck's own
    'log ... append', which keeps the log of the run it continues). The thermo lines drive a
    tqdm bar: the simulated time against the deck's 'sphcast fill: tend T' line, or the
    casting's fill against 'sphcast fill: full F'; ERROR lines are shown. Returns LAMMPS'
    exit status. The one runner of ``sphcast fill``, for case files and for decks."""
    from tqdm import tqdm

    from .. import lmp_command, lmp_env

    log = "none" if append else str(out / "log.lammps")
    cmd = list(launcher or []) + lmp_command() + ["-in", str(deck), "-log", log, "-nocite"]
    for k, v in (variables or {}).items():
        cmd += ["-var", k, str(v)]
    env = lmp_env()
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    bar = tqdm(total=1000, unit="‰", disable=not progress, file=sys.stderr,
               bar_format="{l_bar}{bar}| {elapsed}<{remaining} {postfix}")
    target = None           # ("time", tend) or ("full", fraction)
    cols = fcol = None
    with open(out / "screen.txt", "a" if append else "w") as screen:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, env=env, bufsize=1)
        try:
            for line in proc.stdout:
                screen.write(line)
                w = line.split()
                if line.startswith("sphcast fill: tend"):
                    target = ("time", float(w[-1]))
                elif line.startswith("sphcast fill: full ") and w[3] != "at":
                    target = ("full", float(w[3]))       # "full F tmax T"
                elif line.startswith("sphcast fill: full at"):
                    target = ("time", float(w[-1]))      # "full at T s, tend T2"
                elif w and w[0] == "Step" and "Time" in w:
                    cols = {name: k for k, name in enumerate(w)}
                    # the casting's fill (case files), else the whole cavity's (decks)
                    fcol = next((cols[c] for c in ("v_cfill", "v_fill", "c_fill[1]")
                                 if c in cols), None)
                elif cols and len(w) == len(cols) and w[0].isdigit() and target:
                    try:
                        t = float(w[cols["Time"]])
                        cf = float(w[fcol]) if fcol is not None else float("nan")
                    except (ValueError, KeyError):
                        continue
                    frac = t / target[1] if target[0] == "time" else cf / target[1]
                    if frac == frac:
                        bar.n = int(1000 * min(max(frac, 0.0), 1.0))
                    bar.set_postfix_str(f"t {t:.3f} s, {100 * cf:.1f} % full")
                elif line.startswith("ERROR"):
                    tqdm.write(line.rstrip(), file=sys.stderr)
            rc = proc.wait()
        except KeyboardInterrupt:
            proc.terminate()
            proc.wait()
            raise
        finally:
            bar.close()
    return rc


def run_case(case_path, out: Path | None = None, **kw) -> dict:
    """Load, prepare (or resume), run and analyse a case file; returns the summary."""
    case = load_case(case_path)
    return run_with(case, Path(out or f"{case.path.parent.name}_out").resolve(), **kw)


def run_with(case: Case, out: Path, nranks: int | None = None, progress: bool = True,
             resume: bool = False, pictures: bool = True, command: str | None = None) -> dict:
    """Prepare (or resume), run and analyse a case; returns the summary. CaseError for a
    mistake in the case or a failed run (the folder then says why in status.json)."""
    from .fill import FillError, newest_restart

    out = Path(out).resolve()
    np_ = nranks or case.np
    variables = {}
    before = 0.0                 # wall time of the runs this one continues
    if resume:
        st = status(out)
        if not st:
            raise CaseError(f"--resume: {out} holds no case run (no status.json)")
        if st.get("state") == "complete":
            raise CaseError(f"--resume: {out} is complete already")
        if st.get("state") == "ran":          # LAMMPS finished; only the answers are missing
            return _answer(out, st.get("wall_s"), pictures)
        try:
            step, rst = newest_restart(out)
        except FillError as e:
            raise CaseError(f"{e} (run the case again without --resume)") from None
        variables = {"resume": "yes", "rfile": str(rst)}
        before = st.get("wall_s", 0.0)
        print(f"sphcast fill: resuming {out} from {rst.name} (step {step})", file=sys.stderr)
    else:
        prepare(case, out, command)
    print(f"sphcast fill: {case.path} -> {out}" + (f" on {np_} ranks" if np_ > 1 else ""),
          file=sys.stderr)
    set_status(out, "running", ranks=np_, started=time.strftime("%Y-%m-%dT%H:%M:%S"))
    t0 = time.perf_counter()
    try:
        rc = run_lammps(out / "in.casting", out, variables or {},
                        [mpirun(), "-np", str(np_)] if np_ > 1 else None,
                        progress=progress, append=resume)
    except KeyboardInterrupt:
        set_status(out, "interrupted", wall_s=before + time.perf_counter() - t0,
                   reason="interrupted by the user; sphcast fill --resume continues it")
        raise
    wall = before + time.perf_counter() - t0
    if rc != 0:
        set_status(out, "failed", wall_s=wall, reason=f"LAMMPS stopped with status {rc}; see "
                   "log.lammps (sphcast fill --resume continues from the last restart file)")
        raise CaseError(f"LAMMPS stopped with status {rc}; see {out / 'log.lammps'}")
    set_status(out, "ran", wall_s=wall)
    return _answer(out, wall, pictures)


def _answer(out: Path, wall, pictures: bool) -> dict:
    """The answers of a run LAMMPS finished; the folder is complete once they are written
    (without pictures it stays "ran": --pictures-only or --resume makes them)."""
    if not pictures:
        return {}
    from .answers import make_answers

    summary = make_answers(out)
    set_status(out, "complete", wall_s=wall)
    return summary


def _mm(dx: float) -> str:
    return f"{dx * 1e3:g}".replace(".", "p")


def main_case(args) -> int:
    """``sphcast fill CASE.toml`` (args from sphcast.casting.fill's parser)."""
    import dataclasses

    from ..io import public_path

    try:
        if args.var:
            k, v = args.var[0]
            raise CaseError(f"-var {k} {v}: a case file takes no deck variables; set [run] "
                            f"{k} (or --dx for dx) in the case file, or run the deck: "
                            f"sphcast fill {Path(args.case) / 'in.*'} -var {k} {v}")
        if args.np is not None and args.np < 1:
            raise CaseError(f"--np must be at least 1 (got {args.np})")
        case = load_case(args.case)
        dxs = []
        for w in [a for a in args.dx.split(",") if a.strip()] if args.dx else []:
            try:
                dxs.append(float(w))
            except ValueError:
                raise CaseError(f"--dx: {w!r} is not a number (metres)") from None
            if not dxs[-1] > 0:
                raise CaseError(f"--dx: {w!r} must be positive")
        out = Path(args.out or f"{case.path.parent.name}_out").resolve()
        cmd = "sphcast fill " + public_path(args.case) + (f" --dx {args.dx}" if args.dx else "")
        if len(dxs) > 1:
            from .resolution import study

            study(case, dxs, out, args, cmd)
            return 0
        if dxs:
            case = dataclasses.replace(case, dx=dxs[0])
        if args.pictures_only:
            st = status(out)
            if st.get("state") not in ("ran", "complete"):
                raise CaseError(f"--pictures-only: {out} holds no finished run (state "
                                f"{st.get('state', 'none')}); --resume continues it")
            s = _answer(out, st.get("wall_s"), True)
        else:
            s = run_with(case, out, args.np, progress=not args.quiet, resume=args.resume,
                         pictures=not args.no_pictures, command=cmd)
        if s:
            print_summary(s, out)
    except CaseError as e:
        print(f"sphcast fill: error: {e}", file=sys.stderr)
        return 1
    return 0


def print_summary(s: dict, out: Path) -> None:
    ft = s.get("casting_full_time")
    print(f"sphcast fill: casting {100 * (s.get('final_casting_fill') or 0):.1f} % full at "
          f"t = {s['final_time']:.3f} s" + (f" ({100 * s['casting_full_fraction']:g} % at "
          f"{ft:.3f} s)" if ft else "") + f"; particles outside the mould (max): "
          f"{s['max_outside']}", file=sys.stderr)
    print(f"sphcast fill: answers in {out}: report.md summary.json fill_sequence.png "
          "fill_curve.png last_to_fill.png risk.png paraview/metal.pvd", file=sys.stderr)
