"""``sphcast fill CASE``: run a casting fill deck with a progress bar and make its pictures.

``CASE`` is a case folder holding one deck ``in.*`` (for example ``inputs/casting/plate``)
or a deck file. The deck runs under ``lmp`` (``--np N``: ``mpirun -np N lmp``) with
``-var out OUTDIR``; its thermo output drives a progress bar (fill %, simulated time, ETA).
Afterwards the output folder holds, besides what the deck wrote (log, dumps, fill.txt,
wall.arrival, restart files):

* ``fill_sequence.png``: four instants of the fill, front view, coloured by speed
  (like the paper's Fig. 4);
* ``fill_curve.png``: fill fraction against time, with the ideal ``Q t / V``;
* ``last_to_fill.png``: the first-arrival time of the metal on the front mould wall;
* ``summary.json``: the fill metrics (fill time, mass, leaks, surface profiles).

See docs/casting.md.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from pathlib import Path

import numpy as np

#: The instants of the fill-sequence strip: fractions of the plate volume filled.
STRIP_FRACTIONS = (0.05, 0.2, 0.45, 0.8)
#: Surface profiles are averaged over the frames within this plate fraction of an instant.
PROFILE_WINDOW = 0.04


class FillError(Exception):
    """A problem with the case or its output; ``str()`` is the one-line reason."""


# ---------------------------------------------------------------------------- running


def find_deck(case: str | Path) -> Path:
    """The deck of a case folder (its one ``in.*`` file) or the deck file itself. A relative
    folder not found from the working directory is looked up in the installed inputs."""
    p = Path(case)
    if not p.exists():
        from .. import _HERE  # the package folder; inputs/ is installed beside it

        alt = _HERE / p if not p.is_absolute() else p
        if not alt.exists() and p.parts and p.parts[0] == "inputs":
            alt = _HERE / "inputs" / Path(*p.parts[1:])
        if not alt.exists():
            raise FillError(f"{case}: no such case folder or deck")
        p = alt
    if p.is_dir():
        decks = sorted(d for d in p.glob("in.*") if d.is_file())
        if len(decks) != 1:
            raise FillError(f"{case}: expected one deck in.* in the folder, found "
                            f"{len(decks)}")
        return decks[0].resolve()
    return p.resolve()


def deck_index_vars(deck: Path) -> dict[str, str]:
    """The deck's ``variable NAME index VALUE`` defaults."""
    out = {}
    for line in deck.read_text().splitlines():
        w = line.split("#", 1)[0].split()
        if len(w) >= 4 and w[0] == "variable" and w[2] == "index":
            out[w[1]] = " ".join(w[3:]).strip('"')
    return out


def restart_step(path: Path) -> int:
    """The time step a LAMMPS restart file was written at (read by LAMMPS); -1 when LAMMPS
    cannot read the file (e.g. cut short by the interruption)."""
    from .. import lammps as make_lammps

    l = make_lammps()
    try:
        l.command(f"read_restart {path}")
        return int(l.get_thermo("step"))
    except Exception as e:    # the lammps module raises a plain Exception with the ERROR
        if "ERROR" not in str(e):
            raise
        return -1
    finally:
        l.close()


def newest_restart(out: Path) -> tuple[int, Path]:
    """(step, file): restart.a or restart.b of an output folder, whichever holds the later
    step (the deck writes them in turn every ``rsteps`` steps; one may be cut short by the
    interruption, then the other)."""
    cands = [(restart_step(out / n), out / n) for n in ("restart.a", "restart.b")
             if (out / n).exists()]
    cands = [c for c in cands if c[0] >= 0]
    if not cands:
        raise FillError(f"--resume: no readable restart.a or restart.b in {out}")
    return max(cands)


def run_case(deck: Path, out: Path, variables: dict[str, str], np_ranks: int = 1,
             progress: bool = True, append: bool = False) -> int:
    """Run the deck with ``-var out OUT``; return LAMMPS' exit status (the progress bar and
    the logs: sphcast.casting.run.run_lammps). ``append``: a resumed run."""

    out.mkdir(parents=True, exist_ok=True)
    vars_ = dict(variables)
    vars_["out"] = str(out)
    dvars = deck_index_vars(deck)
    if "stl" in dvars and "stl" not in variables:
        stl = Path(dvars["stl"])
        if not stl.is_absolute() and not stl.exists():
            # the deck's default is relative to the source tree: use the deck's own folder
            cand = deck.parent / stl.name
            if cand.exists():
                vars_["stl"] = str(cand)
    if "here" in dvars and "here" not in variables:
        # the deck's folder, for the files it includes (the plate's thermal.lmp)
        vars_["here"] = str(deck.parent.resolve())
    launcher = None
    if np_ranks > 1:
        from .. import mpirun

        try:
            launcher = [mpirun(), "-np", str(np_ranks)]
        except FileNotFoundError as e:
            raise FillError(f"--np: {e}") from None
    from .run import run_lammps

    return run_lammps(deck, out, vars_, launcher, progress=progress, append=append)


# ---------------------------------------------------------------------------- reading


def _step_of(path: Path) -> int:
    m = re.search(r"\.(\d+)\.dump$", path.name)
    return int(m.group(1)) if m else -1


def read_frames(out: Path):
    """The metal dump frames in time order: a list of dicts (step, file, id, x (n,3),
    v (n,3), and every other dumped column by its name), read by sphcast.io.read_dump (one
    file per frame: the number of atoms grows). Empty frames are left out."""
    from ..io import read_dump

    files = sorted(out.glob("metal.*.dump"), key=_step_of)
    frames = []
    for f in files:
        d = read_dump(f)
        if d["natoms"] == 0:
            continue
        d["file"] = f
        d["x"] = np.stack([d["x"], d["y"], d["z"]], axis=1)
        d["v"] = (np.stack([d["vx"], d["vy"], d["vz"]], axis=1) if "vx" in d
                  else np.zeros_like(d["x"]))
        frames.append(d)
    return frames


def read_fill(out: Path) -> np.ndarray:
    """fill.txt as an array: time, fill, mass_in, vsurf_max, frac_fast, outside,
    mass_injected, atoms, pour_held (and, from decks that write them, guarded and
    pour_rate)."""
    p = out / "fill.txt"
    if not p.exists():
        raise FillError(f"{p}: missing (did the run start?)")
    a = np.loadtxt(p, comments="#", ndmin=2)
    # a resumed run (sphcast fill --resume) appends from the step of its restart file: the
    # rows an interrupted run wrote after that step are superseded by the resumed ones
    keep = np.ones(len(a), dtype=bool)
    for k in range(1, len(a)):
        if a[k, 0] <= a[k - 1, 0]:
            keep[:k] &= a[:k, 0] < a[k, 0]
    return a[keep]


def frame_times(out: Path, frames) -> np.ndarray:
    """The simulated time of each frame, from the step-time pairs in fill.txt and the log."""
    st = _step_time_table(out)
    steps = np.array([fr["step"] for fr in frames], float)
    return np.interp(steps, st[:, 0], st[:, 1])


def _step_time_table(out: Path) -> np.ndarray:
    """(step, time) from the thermo lines of the log, one time per step (the last one
    logged: a resumed run logs again the steps after its restart file)."""
    from ..io import read_thermo

    log = out / "log.lammps"
    rows = {}
    for cols, block in read_thermo(log):
        if "Time" not in cols:
            continue
        k = cols.index("Time")
        for r in block:
            rows[r[0]] = r[k]
    if not rows:
        raise FillError(f"{log}: no thermo output")
    return np.array(sorted(rows.items()))


def read_arrival(out: Path) -> np.ndarray:
    """wall.arrival: id type x y z arrival (arrival -1: never reached)."""
    p = out / "wall.arrival"
    if not p.exists():
        raise FillError(f"{p}: missing (the run did not finish)")
    from ..io import read_dump

    d = read_dump(p)
    return np.stack([d["id"], d["type"], d["x"], d["y"], d["z"], d["c_fill[3]"]], axis=1)


# ---------------------------------------------------------------------------- analysis


def plate_box(**dims) -> tuple[np.ndarray, np.ndarray]:
    """The plate (casting) part of the plate mould, metres."""
    from .plate import parts

    p = parts(**dims)[0]
    return np.asarray(p.lo) * 1e-3, np.asarray(p.hi) * 1e-3


def plate_fraction(x: np.ndarray, dx: float, lo, hi) -> float:
    """Fraction of the plate's volume holding metal (particle count x dx^3 / volume)."""
    inside = np.all((x >= lo) & (x <= hi), axis=1)
    return float(inside.sum() * dx**3 / np.prod(np.asarray(hi) - np.asarray(lo)))


def cavity_sites(dx: float, **dims) -> np.ndarray:
    """The lattice sites of the plate mould's cavity (cell centres (i + 1/2) dx inside one of
    its boxes), metres: the places a fully packed fill puts one particle each."""
    from .plate import parts

    pts = []
    for b in parts(**dims):
        lo, hi = np.asarray(b.lo) * 1e-3, np.asarray(b.hi) * 1e-3
        axes = [np.arange(np.floor(l / dx), np.ceil(h / dx)) * dx + 0.5 * dx
                for l, h in zip(lo, hi)]
        g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        pts.append(g[np.all((g > lo) & (g < hi), axis=1)])
    g = np.concatenate(pts)
    key = np.round(g / dx * 2).astype(np.int64)
    _, keep = np.unique(key, axis=0, return_index=True)
    return g[np.sort(keep)]


def occupied_fraction(x: np.ndarray, sites: np.ndarray, dx: float, radius: float = 0.75):
    """Fraction of the sites with a metal particle within radius x dx: the volume the metal
    takes up, which a particle count (or the mass) cannot see. A foam (metal held at more
    than the lattice spacing) occupies every site with fewer particles than sites."""
    from scipy.spatial import cKDTree

    if len(x) == 0:
        return 0.0
    d, _ = cKDTree(x).query(sites, k=1, distance_upper_bound=radius * dx)
    return float(np.isfinite(d).mean())


def surface_profile(x: np.ndarray, dx: float, lo, hi, nbins: int = 10):
    """Free-surface height of the metal in the plate per x bin: the equivalent height of
    the metal in the bin's column, z_lo + count dx^3 / (bin width x thickness). Returns bin
    centres and heights above the plate's bottom (m)."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    inside = np.all((x >= lo) & (x <= hi), axis=1)
    xs = x[inside, 0]
    edges = np.linspace(lo[0], hi[0], nbins + 1)
    cnt, _ = np.histogram(xs, bins=edges)
    width = edges[1] - edges[0]
    height = cnt * dx**3 / (width * (hi[1] - lo[1]))
    return 0.5 * (edges[1:] + edges[:-1]), height


def middle_minus_sides(heights: np.ndarray) -> float:
    """Mean height of the middle fifth of the bins minus the mean of the outer fifth each
    side (positive: higher in the middle)."""
    n = len(heights)
    k = max(1, n // 5)
    mid = heights[(n - k) // 2:(n - k) // 2 + k]
    sides = np.concatenate([heights[:k], heights[-k:]])
    return float(mid.mean() - sides.mean())


def choose_instants(fracs: np.ndarray, targets=STRIP_FRACTIONS) -> list[int]:
    """Index of the first frame reaching each plate fill fraction (the last frame if none)."""
    out = []
    for t in targets:
        k = np.flatnonzero(fracs >= t)
        out.append(int(k[0]) if len(k) else len(fracs) - 1)
    return out


def depth_outside(x: np.ndarray, dx: float, open_top: float = 2.0, **dims) -> np.ndarray:
    """How far each particle (n x 3, m) lies outside the plate's cavity, the union of its
    boxes: the distance to the nearest box, 0 inside. The sprue's top is open: above it,
    within its footprint, up to open_top dx counts as inside."""
    from .plate import parts

    boxes = parts(**dims)
    d = np.full(len(x), np.inf)
    for b in boxes:
        lo, hi = np.asarray(b.lo) * 1e-3, np.asarray(b.hi) * 1e-3
        gap = np.maximum(np.maximum(lo - x, x - hi), 0.0)
        d = np.minimum(d, np.sqrt((gap**2).sum(axis=1)))
    sprue = boxes[-1]
    lo, hi = np.asarray(sprue.lo) * 1e-3, np.asarray(sprue.hi) * 1e-3
    top = np.all((x[:, :2] >= lo[:2]) & (x[:, :2] <= hi[:2]), axis=1)
    top &= (x[:, 2] >= hi[2]) & (x[:, 2] <= hi[2] + open_top * dx)
    d[top] = 0.0
    return d


def analyse(out: Path, dx: float, q: float | None = None, volume: float | None = None,
            frames=None, hb: float | None = None) -> dict:
    """Fill metrics and the surface profiles at the strip's instants (summary.json). With hb
    (in.plate's ``-var pour head``, the basin's head in m) the ideal fill time is the
    falling-head one (sphcast.casting.plate.head_fill_time), not V/Q, and there is no rho0 Q t check
    (the rate falls: the deck writes it in fill.txt's column pour_rate)."""
    from .plate import cavity_volume, head_fill_time

    volume = volume or cavity_volume()
    fill = read_fill(out)
    t, f = fill[:, 0], fill[:, 1]
    if frames is None:
        frames = read_frames(out)
    times = frame_times(out, frames)
    lo, hi = plate_box()
    pf = np.array([plate_fraction(fr["x"], dx, lo, hi) for fr in frames])
    inst = choose_instants(pf)
    profiles = []
    for k, target in zip(inst, STRIP_FRACTIONS):
        # the profile averaged over the frames within PROFILE_WINDOW of the instant's plate
        # fraction (a splashing surface is noisy frame to frame)
        near = [j for j in range(len(frames)) if abs(pf[j] - target) <= PROFILE_WINDOW] or [k]
        hs = [surface_profile(frames[j]["x"], dx, lo, hi)[1] for j in near]
        xc = surface_profile(frames[k]["x"], dx, lo, hi)[0]
        hgt = np.mean(hs, axis=0)
        profiles.append({"time": float(times[k]), "plate_fraction": float(pf[k]),
                         "frames_averaged": len(near),
                         "x": xc.tolist(), "height": hgt.tolist(),
                         "middle_minus_sides": middle_minus_sides(hgt)})
    reached = np.flatnonzero(f >= 0.99)
    # the wall's first layer of particle centres is dx/2 outside the cavity's faces
    depths = [depth_outside(fr["x"], dx) / dx for fr in frames]
    past_first = [int((dd > 0.5 + 1e-6).sum()) for dd in depths]
    sites = cavity_sites(dx)
    occ = np.array([occupied_fraction(fr["x"], sites, dx) for fr in frames])
    full = np.flatnonzero(occ >= 0.99)
    s = {
        "dx": dx,
        "cavity_volume": volume,
        "flow_rate": q,
        "pour": "head" if hb else "constant",
        "head": hb,
        "ideal_fill_time": (head_fill_time(q, hb) if hb else volume / q) if q else None,
        "fill_time_99": float(t[reached[0]]) if len(reached) else None,
        # the cavity's lattice sites with metal within 0.75 dx: the volume taken up
        "cavity_sites": int(len(sites)),
        "occupied_final": float(occ[-1]) if len(occ) else 0.0,
        "fill_time_occupied_99": float(times[full[0]]) if len(full) else None,
        "particles_per_site_final": float(len(frames[-1]["x"]) / len(sites)) if frames else 0.0,
        "occupied_curve": {"time": [float(a) for a in times], "occupied": occ.tolist()},
        "final_time": float(t[-1]),
        "final_fill": float(f[-1]),
        "mass_inside": float(fill[-1, 2]),
        "mass_injected": float(fill[-1, 6]),
        "max_outside": int(fill[:, 5].max()),
        # per dump frame: metal past the plane of the first wall layer's centres, deepest
        "max_past_first_layer": int(max(past_first)) if past_first else 0,
        "frames_past_first_layer": int(sum(1 for n in past_first if n > 0)),
        "frames": len(frames),
        "max_depth_dx": float(max((dd.max() for dd in depths if len(dd)), default=0.0)),
        "max_vsurf_plate": float(fill[:, 3].max()),
        "max_frac_fast_plate": float(fill[:, 4].max()),
        "pour_held": float(fill[-1, 8]) if fill.shape[1] > 8 else 0.0,
        # fix sphcast/wall guard: particles put back at the first wall layer (decks with it)
        "guarded": int(fill[-1, 9]) if fill.shape[1] > 9 else 0,
        "instants": profiles,
        # the mound over the ingate through the whole fill: middle minus sides of every
        # frame's profile (not averaged), against the plate's fill fraction
        "mound_curve": {"time": [float(a) for a in times], "plate_fraction": pf.tolist(),
                        "middle_minus_sides": [middle_minus_sides(
                            surface_profile(fr["x"], dx, lo, hi)[1]) for fr in frames]},
    }
    if q and not hb:
        # mass against rho0 Q t while the inlet runs (t < V/Q)
        run = t < 0.95 * volume / q
        if run.any():
            k = np.flatnonzero(run)[-1]
            s["mass_check_time"] = float(t[k])
            s["mass_injected_at"] = float(fill[k, 6])
    return s


# ---------------------------------------------------------------------------- pictures


def make_pictures(out: Path, dx: float, q: float | None = None, hb: float | None = None) -> dict:
    """fill_sequence.png, fill_curve.png, last_to_fill.png and summary.json in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plate import cavity_volume, parts

    volume = cavity_volume()
    frames = read_frames(out)
    s = analyse(out, dx, q, volume, frames, hb=hb)
    times = frame_times(out, frames)
    lo, hi = plate_box()
    pf = np.array([plate_fraction(fr["x"], dx, lo, hi) for fr in frames])
    inst = choose_instants(pf)
    boxes = parts()
    cmd = f"sphcast fill (output {out.name})"

    # the fill sequence: front view (x-z), coloured by speed
    fig, axs = plt.subplots(1, 4, figsize=(16, 4.4), constrained_layout=True)
    vmax = 1.0
    for ax, k, lab in zip(axs, inst, ("t1", "t2", "t3", "t4")):
        fr = frames[k]
        sp = np.linalg.norm(fr["v"], axis=1)
        for b in boxes:
            ax.add_patch(plt.Rectangle((b.lo[0] * 1e-3, b.lo[2] * 1e-3),
                                       (b.hi[0] - b.lo[0]) * 1e-3, (b.hi[2] - b.lo[2]) * 1e-3,
                                       fill=False, lw=0.6, ec="0.5"))
        order = np.argsort(fr["x"][:, 1])  # front (small y) drawn last
        sc = ax.scatter(fr["x"][order[::-1], 0], fr["x"][order[::-1], 2], c=sp[order[::-1]],
                        s=4 if dx >= 0.0015 else 1, cmap="turbo", vmin=0.0, vmax=vmax,
                        linewidths=0)
        ax.set_title(f"{lab}: t = {times[k]:.2f} s, plate {100 * pf[k]:.0f}% full")
        ax.set_aspect("equal")
        ax.set_xlim(-0.004, 0.120)
        ax.set_ylim(-0.004, max(b.hi[2] for b in boxes) * 1e-3 + 0.004)
        ax.set_xlabel("x (m)")
    axs[0].set_ylabel("z (m)")
    fig.colorbar(sc, ax=axs, label="speed (m/s)", shrink=0.8)
    fig.suptitle(f"Bottom-gated plate, dx = {dx * 1e3:g} mm: fill sequence (front view). "
                 f"Made by: {cmd}", fontsize=9)
    fig.savefig(out / "fill_sequence.png", dpi=110)
    plt.close(fig)

    # the fill curve
    fill = read_fill(out)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(fill[:, 0], fill[:, 1], label="fill fraction (compute sphcast/fill)")
    if q and not hb:
        tt = np.linspace(0, fill[-1, 0], 50)
        ax.plot(tt, np.minimum(q * tt / volume, 1.0), "k--", lw=0.8, label="Q t / V")
    elif q and fill.shape[1] > 10:
        # the falling-head pour: the integral of the rate the deck logged
        vin = np.concatenate([[0.0], np.cumsum(0.5 * (fill[1:, 10] + fill[:-1, 10])
                                               * np.diff(fill[:, 0]))])
        ax.plot(fill[:, 0], np.minimum(vin / volume, 1.0), "k--", lw=0.8,
                label="integral of the pour rate / V")
    ax.plot(times, pf, ".", ms=3, label="plate fraction (dumps)")
    occ = s.get("occupied_curve")
    if occ:
        ax.plot(occ["time"], occ["occupied"], "-", lw=0.8,
                label="cavity sites occupied (metal within 0.75 dx)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("fraction filled")
    ax.legend()
    ax.set_title(f"Fill curve, dx = {dx * 1e3:g} mm\nMade by: {cmd}", fontsize=9)
    fig.savefig(out / "fill_curve.png", dpi=110)
    plt.close(fig)

    # the mound over the ingate (higher in the middle at t3, flatter at t4?)
    mc = s["mound_curve"]
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    ax.plot(100 * np.array(mc["plate_fraction"]), 1e3 * np.array(mc["middle_minus_sides"]),
            ".-", ms=3, lw=0.7, label="each dump frame")
    for p_, lab in zip(s["instants"], ("t1", "t2", "t3", "t4")):
        ax.plot(100 * p_["plate_fraction"], 1e3 * p_["middle_minus_sides"], "o", ms=6)
        ax.annotate(lab, (100 * p_["plate_fraction"], 1e3 * p_["middle_minus_sides"]),
                    textcoords="offset points", xytext=(4, 4))
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("plate filled (%)")
    ax.set_ylabel("middle minus sides (mm)")
    ax.legend(fontsize=8)
    ax.set_title(f"Surface height over the ingate minus at the sides, dx = {dx * 1e3:g} mm\n"
                 f"(instants: averaged over frames within {100 * PROFILE_WINDOW:g} % of fill)"
                 f"\nMade by: {cmd}", fontsize=8)
    fig.savefig(out / "mound.png", dpi=110)
    plt.close(fig)

    # last to fill: first arrival on the front wall (the wall layer next to y = 0)
    try:
        arr = read_arrival(out)
    except FillError:
        arr = None
    if arr is not None and len(arr):
        y = arr[:, 3]
        front = (y < 0.0) & (y > -dx)          # the first layer in front of the plate
        sel = arr[front]
        fig, ax = plt.subplots(figsize=(8, 3.8), constrained_layout=True)
        got = sel[:, 5] >= 0
        ax.scatter(sel[~got, 2], sel[~got, 4], c="0.8", s=6, marker="s", linewidths=0,
                   label="never reached")
        sc = ax.scatter(sel[got, 2], sel[got, 4], c=sel[got, 5], s=6, marker="s",
                        cmap="viridis", linewidths=0)
        fig.colorbar(sc, ax=ax, label="first arrival of metal (s)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
        ax.set_title(f"Last to fill: first arrival on the front mould wall (y = -dx/2), "
                     f"dx = {dx * 1e3:g} mm\nMade by: {cmd}", fontsize=9)
        fig.savefig(out / "last_to_fill.png", dpi=110)
        plt.close(fig)
        if got.any():
            k = np.argmax(np.where(got, sel[:, 5], -1))
            s["last_to_fill"] = {"x": float(sel[k, 2]), "z": float(sel[k, 4]),
                                 "time": float(sel[k, 5])}
        s["front_wall_never_reached"] = int((~got).sum())
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(s, indent=1))
    os.replace(tmp, out / "summary.json")
    return s


# ---------------------------------------------------------------------------- CLI


def add_parser(sub) -> None:
    p = sub.add_parser("fill", help="run a casting fill case with a progress bar and pictures",
                       description="Run a casting case (CASE.toml, or a folder holding "
                       "case.toml: any mould from its STL, docs/casting.md) or a casting deck "
                       "(a deck file, or a folder with one in.* deck and no case.toml), and "
                       "make the fill pictures and summary.")
    p.add_argument("case", help="case file or folder (e.g. inputs/casting/plate), or a deck "
                   "file (e.g. inputs/casting/plate/in.plate)")
    p.add_argument("-o", "--out", help="output folder (default: <case>_out, e.g. plate_out)")
    p.add_argument("-var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="a deck variable (e.g. -var dx 0.001)")
    p.add_argument("--np", type=int, default=None,
                   help="MPI ranks (mpirun -np N; default: the case's [run] np, a deck's 1)")
    p.add_argument("--dx", default="",
                   help="case files: the particle spacing (m) instead of [run] dx; a comma "
                        "list (e.g. 0.003,0.002,0.0015) runs the case at each and compares "
                        "the answers (OUT/dx_<mm>/, OUT/resolution.md)")
    p.add_argument("--no-pictures", action="store_true", help="run only")
    p.add_argument("--pictures-only", action="store_true",
                   help="only remake the pictures of an existing output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run of this output folder from its newest "
                        "restart file (restart.a / restart.b); give the same -var values")


def is_case_file(case: str | Path) -> bool:
    """A case file (CASE.toml) or a folder holding case.toml: run by sphcast.casting."""
    p = Path(case)
    if not p.exists() and not p.is_absolute():
        from .. import _HERE

        alt = _HERE / "inputs" / Path(*p.parts[1:]) if p.parts and p.parts[0] == "inputs" else p
        p = alt if alt.exists() else p
    return (p.is_file() and p.suffix == ".toml") or (p.is_dir() and (p / "case.toml").is_file())


def main(args) -> int:
    if is_case_file(args.case):
        from .run import main_case

        return main_case(args)
    if args.dx:
        print("sphcast fill: error: --dx is for case files (CASE.toml); a deck takes "
              "-var dx VALUE", file=sys.stderr)
        return 1
    args.np = 1 if args.np is None else args.np
    try:
        deck = find_deck(args.case)
        name = deck.name[3:] if deck.name.startswith("in.") else deck.stem
        out = Path(args.out or f"{name}_out").resolve()
        if args.np < 1:
            raise FillError(f"--np must be at least 1 (got {args.np})")
        dvars = deck_index_vars(deck)
        variables = dict(args.var)
        for k in variables:
            if k not in dvars and k != "out":
                raise FillError(f"-var {k}: the deck {deck.name} has no variable {k} "
                                f"(it has: {', '.join(sorted(dvars))})")
        dx = float(variables.get("dx", dvars.get("dx", "nan")))
        q = float(variables.get("Q", dvars.get("Q", "nan")))
        pour = variables.get("pour", dvars.get("pour", "constant"))
        hb = float(variables.get("Hb", dvars.get("Hb", "nan"))) if pour == "head" else None
        if args.resume and not args.pictures_only:
            if "resume" not in dvars or "rfile" not in dvars:
                raise FillError(f"--resume: the deck {deck.name} has no variables resume, rfile")
            rstep, rst = newest_restart(out)
            variables["resume"] = "yes"
            variables["rfile"] = str(rst)
            print(f"sphcast fill: resuming from {rst} (step {rstep})", file=sys.stderr)
        if not args.pictures_only:
            print(f"sphcast fill: {deck} -> {out}" + (f" on {args.np} ranks" if args.np > 1 else ""),
                  file=sys.stderr)
            rc = run_case(deck, out, variables, args.np, progress=not args.quiet,
                          append=args.resume)
            if rc != 0:
                raise FillError(f"LAMMPS stopped with status {rc}; see {out / 'log.lammps'}")
        if not args.no_pictures:
            s = make_pictures(out, dx, q if math.isfinite(q) else None, hb=hb)
            ft = s.get("fill_time_99")
            ideal = "V/Q" if hb is None else "falling head"
            print(f"sphcast fill: fill {100 * s['final_fill']:.1f}% at t = {s['final_time']:.3f} s"
                  + (f"; 99% at {ft:.3f} s ({ideal} = {s['ideal_fill_time']:.3f} s)" if ft else "")
                  + f"; particles outside the mould (max): {s['max_outside']}", file=sys.stderr)
            print(f"sphcast fill: pictures in {out}: fill_sequence.png fill_curve.png "
                  "mound.png last_to_fill.png summary.json", file=sys.stderr)
    except FillError as e:
        print(f"sphcast fill: error: {e}", file=sys.stderr)
        return 1
    return 0
