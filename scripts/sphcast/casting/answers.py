"""The casting answers of a case's output folder, for any mould.

From ``fill.txt``, the metal dumps, ``wall.arrival`` and ``geometry.npz`` (the lattice:
its interior sites and which belong to the casting):

* ``fill_sequence.png``: the metal at 25/50/75/95 % of the casting (``INSTANTS``) in the two
  views that show the casting best (its two largest projections), coloured by speed, with
  Campbell's critical speed marked on the colour bar;
* ``fill_curve.png``: the casting's and the cavity's fill against time, with the ideal one;
* ``last_to_fill.png``: the first arrival of the metal on the whole surface of the casting
  (the first wall layer bounding it), seen from both sides in both views;
* ``risk.png``: the fraction of the casting's free surface faster than vcrit against time,
  and where in the casting the metal arrived with a free surface faster than vcrit;
* ``paraview/``: the ParaView / OVITO time series (:mod:`sphcast.casting.vtk`);
* ``summary.json`` and ``report.md``: the numbers a foundry engineer reads first.

A casting site is *filled* at the first dump frame with a metal particle within 0.75 dx of
it; it is *filled under risk* when the particle nearest to it in that frame is on the free
surface (compute sphcast/fill's flag) and faster than vcrit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .fill import frame_times, read_arrival, read_fill, read_frames
from ..io import loop_time, write_atomic

#: The fill-sequence instants: fractions of the casting filled.
INSTANTS = (0.25, 0.5, 0.75, 0.95)
#: A site is filled when metal is within this many dx of it.
OCCUPIED = 0.75
AXES = "xyz"


class Lattice:
    """The case's lattice (geometry.npz): interior sites, casting sites, cell lookup."""

    def __init__(self, out: Path):
        g = np.load(out / "geometry.npz")
        self.origin = g["origin"]
        self.dx = float(g["dx"])
        self.ijk = g["interior_ijk"]
        self.casting = g["casting_site"]
        self.cavity_volume = float(g["cavity_volume"])
        self.casting_volume = float(g["casting_volume"])
        self.gravity = g["gravity"]
        self.scale = float(g["scale"])
        self.lo = self.ijk.min(axis=0)
        shape = tuple(self.ijk.max(axis=0) - self.lo + 1)
        self.grid = np.full(shape, -1, np.int64)
        self.grid[tuple((self.ijk - self.lo).T)] = np.arange(len(self.ijk))
        self.sites = self.origin + (self.ijk + 0.5) * self.dx

    def site_of(self, x: np.ndarray) -> np.ndarray:
        """The interior site whose cell holds each position (-1: none)."""
        c = np.floor((x - self.origin) / self.dx).astype(np.int64) - self.lo
        ok = np.all((c >= 0) & (c < np.array(self.grid.shape)), axis=1)
        out = np.full(len(x), -1, np.int64)
        out[ok] = self.grid[tuple(c[ok].T)]
        return out

    def views(self) -> list[tuple[int, int, int]]:
        """The two views that show the casting best: (horizontal, vertical, depth) axes of
        its two largest projections; the axis most against gravity is drawn upwards."""
        ijk = self.ijk[self.casting]
        area = [len(np.unique(np.delete(ijk, a, axis=1), axis=0)) for a in range(3)]
        up = int(np.argmax(np.abs(self.gravity)))
        out = []
        for a in np.argsort(area)[::-1][:2]:
            rest = [k for k in range(3) if k != a]
            if up in rest:
                rest = [k for k in rest if k != up] + [up]
            out.append((rest[0], rest[1], int(a)))
        return out


def _meta(out: Path) -> dict:
    """The case's facts (meta.json, written by the preparation) with its run's status."""
    m = json.loads((out / "meta.json").read_text())
    st = out / "status.json"
    if st.exists():
        d = json.loads(st.read_text())
        m.update({k: d[k] for k in ("ranks", "wall_s") if k in d})
    return m


def fill_history(out: Path, lat: Lattice, frames, times, vcrit: float, opening=None) -> dict:
    """Per casting site: the first time metal was there and whether it came under risk; per
    frame: the casting's fill fraction; the fastest free surface in the casting; the deepest
    any metal got into the wall (the largest coordinate offset from the nearest cavity site,
    in dx: 1 is half a spacing past the cavity's face, the first wall layer's plane)."""
    from scipy.spatial import cKDTree

    n = len(lat.sites)
    tree = cKDTree(lat.sites)
    depth = 0.0
    first = np.full(n, -1.0)
    tarr = np.full(n, np.nan)      # the temperature of the metal that filled it (thermal)
    risk = np.zeros(n, bool)
    cf = []
    vmax = (0.0, None, None)
    for fr, t in zip(frames, times):
        x = fr["x"]
        sp = np.linalg.norm(fr["v"], axis=1)
        surf = fr.get("c_fill[1]", np.zeros(len(x))) > 0.5
        site = lat.site_of(x)
        # metal off the cavity's cells (and not in the open inlet): how far into the wall
        off = site < 0
        if opening is not None:
            off &= ~np.all((x >= opening[0]) & (x <= opening[1]), axis=1)
        if off.any():
            # the largest coordinate offset (p = inf): 1.0 at the first wall layer's plane,
            # at a face and at a corner alike
            depth = max(depth, float(tree.query(x[off], k=1, p=np.inf)[0].max()) / lat.dx)
        incast = (site >= 0) & lat.casting[np.maximum(site, 0)]
        cf.append(np.count_nonzero(incast) / max(int(lat.casting.sum()), 1))
        fast_in = incast & surf
        if fast_in.any():
            k = int(np.argmax(np.where(fast_in, sp, -1)))
            if sp[k] > vmax[0]:
                vmax = (float(sp[k]), x[k].tolist(), float(t))
        todo = np.flatnonzero(first < 0)
        if len(todo) == 0 or len(x) == 0:
            continue
        d, j = cKDTree(x).query(lat.sites[todo], k=1, distance_upper_bound=OCCUPIED * lat.dx)
        hit = np.isfinite(d)
        s = todo[hit]
        first[s] = t
        jj = j[hit]
        risk[s] = surf[jj] & (sp[jj] > vcrit)
        if "f_therm[1]" in fr:
            tarr[s] = fr["f_therm[1]"][jj]
    return {"first": first, "risk": risk, "casting_fraction": np.array(cf), "vmax": vmax,
            "depth": depth, "t_arrival": tarr}


def surface_range(lat: Lattice, frame: dict) -> float | None:
    """How level the metal rises: the highest minus the lowest free-surface particle inside
    the casting (along -gravity, in the case's units; None without surface particles)."""
    x = frame["x"]
    if len(x) == 0:
        return None
    surf = frame.get("c_fill[1]", np.zeros(len(x))) > 0.5
    site = lat.site_of(x)
    inc = surf & (site >= 0) & lat.casting[np.maximum(site, 0)]
    if not inc.any():
        return None
    h = x[inc] @ (-np.asarray(lat.gravity))
    return float((h.max() - h.min()) / lat.scale)


def cold_shut_sites(lat: Lattice, first: np.ndarray, tarr: np.ndarray, below: float) -> np.ndarray:
    """Cold-shut candidates among the casting's sites: where two fronts met (the site was
    filled no earlier than any of its 26 neighbours, and along some lattice direction both
    neighbours were filled before it, from opposite sides) by metal that arrived colder than
    `below` (the liquidus plus the margin). Arrival times are those of the dump frames, so a
    meeting is seen where it takes more than one frame."""
    n = len(first)
    cand = lat.casting & (first >= 0) & np.isfinite(tarr) & (tarr < below)
    idx = np.flatnonzero(cand)
    if len(idx) == 0:
        return np.zeros(n, bool)
    ijk = lat.ijk[idx] - lat.lo
    shape = np.array(lat.grid.shape)

    def neighbour(d):
        q = ijk + d
        ok = np.all((q >= 0) & (q < shape), axis=1)
        k = np.full(len(idx), -1)
        k[ok] = lat.grid[tuple(q[ok].T)]
        return k

    last = np.ones(len(idx), bool)
    meet = np.zeros(len(idx), bool)
    offsets = [np.array(d) for d in np.ndindex(3, 3, 3)]
    for d in offsets:
        d = d - 1
        if not d.any():
            continue
        k = neighbour(d)
        has = k >= 0
        tk = np.where(has, first[np.maximum(k, 0)], -1.0)
        last &= ~(has & (tk > first[idx]))
        if tuple(d) > (0, 0, 0):     # each axis of directions once: d and -d
            k2 = neighbour(-d)
            t2 = np.where(k2 >= 0, first[np.maximum(k2, 0)], -1.0)
            meet |= ((tk >= 0) & (tk < first[idx]) & (t2 >= 0) & (t2 < first[idx]))
    out = np.zeros(n, bool)
    out[idx[last & meet]] = True
    return out


def casting_surface(lat: Lattice, arr: np.ndarray) -> np.ndarray:
    """The wall particles of wall.arrival that bound the casting: first-layer particles
    (an interior site within one spacing) whose nearest interior site is the casting's."""
    from scipy.spatial import cKDTree

    d, j = cKDTree(lat.sites).query(arr[:, 2:5], k=1)
    return (d <= 1.01 * lat.dx) & lat.casting[j]


def choose_frames(fraction: np.ndarray, targets=INSTANTS) -> list[int]:
    """The first frame at or beyond each target fraction (the last frame if never)."""
    out = []
    for f in targets:
        k = np.flatnonzero(fraction >= f)
        out.append(int(k[0]) if len(k) else len(fraction) - 1)
    return out


def _projection(lat: Lattice, sel: np.ndarray, h: int, v: int, values=None, how="any"):
    """A 2D image of the selected sites projected along the third axis (extent in m)."""
    ijk = lat.ijk[sel] - lat.lo
    shape = (lat.grid.shape[v], lat.grid.shape[h])
    img = np.zeros(shape)
    cnt = np.zeros(shape)
    if values is None:
        values = np.ones(len(ijk))
    np.add.at(img, (ijk[:, v], ijk[:, h]), values)
    np.add.at(cnt, (ijk[:, v], ijk[:, h]), 1)
    if how == "mean":
        img = np.where(cnt > 0, img / np.maximum(cnt, 1), np.nan)
    else:
        img = np.where(cnt > 0, 1.0, np.nan)
    e0 = lat.origin + lat.lo * lat.dx
    e1 = e0 + np.array(lat.grid.shape) * lat.dx
    return img, (e0[h], e1[h], e0[v], e1[v])


def _background(ax, lat: Lattice, h: int, v: int, s: float):
    """The cavity (light) and the casting (darker) projected, in the case's units."""
    for sel, shade in ((np.ones(len(lat.ijk), bool), 0.93), (lat.casting, 0.82)):
        img, ext = _projection(lat, sel, h, v)
        ax.imshow(np.where(np.isnan(img), np.nan, shade), extent=[e / s for e in ext],
                  origin="lower", cmap="gray", vmin=0, vmax=1, interpolation="nearest")


def _view_grid(plt, lat: Lattice, views, ncols: int, col_width: float):
    """A figure with a row per view and ``ncols`` panels, each row as tall as its view's
    aspect asks (a thin plate's top view is a strip)."""
    ext = (lat.ijk.max(axis=0) - lat.ijk.min(axis=0) + 1).astype(float)
    ratios = [max(ext[v] / ext[h], 0.15) for h, v, _ in views]
    return plt.subplots(len(views), ncols, squeeze=False, constrained_layout=True,
                        figsize=(col_width * ncols, 1.2 + 0.8 * col_width * sum(ratios)),
                        gridspec_kw={"height_ratios": ratios})


def _label(ax, h, v, units):
    ax.set_xlabel(f"{AXES[h]} ({units})")
    ax.set_ylabel(f"{AXES[v]} ({units})")
    ax.set_aspect("equal")


def make_answers(out: Path) -> dict:
    """Every picture, the ParaView series, summary.json and report.md of ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize

    out = Path(out)
    meta = _meta(out)
    lat = Lattice(out)
    units, s = meta["units"], lat.scale
    vcrit = meta["vcrit"]
    cmd = meta.get("command", "sphcast fill")
    fill = read_fill(out)
    frames = read_frames(out)
    if not frames:
        raise ValueError(f"{out}: no metal dump frames")
    times = frame_times(out, frames)
    op = meta.get("opening")
    hist = fill_history(out, lat, frames, times, vcrit,
                        None if op is None else (np.array(op[0]), np.array(op[1])))
    cfrac = hist["casting_fraction"]
    inst = choose_frames(cfrac)
    views = lat.views()
    ms = max(0.5, min(6.0, 3000.0 / max(len(frames[-1]["x"]), 1) ** 0.75))

    # the fill sequence
    norm = Normalize(0.0, 4 * vcrit)
    fig, axs = _view_grid(plt, lat, views, len(inst), 4.2)
    sc = None
    for r, (h, v, d) in enumerate(views):
        for c, k in enumerate(inst):
            ax = axs[r, c]
            fr = frames[k]
            _background(ax, lat, h, v, s)
            order = np.argsort(-fr["x"][:, d])       # the near side (small depth) drawn last
            sp = np.linalg.norm(fr["v"], axis=1)
            sc = ax.scatter(fr["x"][order, h] / s, fr["x"][order, v] / s, c=sp[order], s=ms,
                            cmap="turbo", norm=norm, linewidths=0)
            ax.set_title(f"t = {times[k]:.3f} s, casting {100 * cfrac[k]:.0f} % full",
                         fontsize=9)
            _label(ax, h, v, units)
    cb = fig.colorbar(sc, ax=axs, label=f"speed (m/s); black line: vcrit = {vcrit:g} m/s",
                      shrink=0.8, extend="max")
    cb.ax.axhline(vcrit, color="k", lw=2.5)
    fig.suptitle(f"Fill sequence (the casting shaded darker). Made by: {cmd}", fontsize=9)
    fig.savefig(out / "fill_sequence.png", dpi=100)
    plt.close(fig)

    # the fill curve
    t = fill[:, 0]
    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    if fill.shape[1] > 11:
        ax.plot(t, 100 * fill[:, 11], label="casting (count x dx^3 / its volume)")
    ax.plot(t, 100 * fill[:, 1], label="cavity with running system (compute sphcast/fill)")
    vin = np.concatenate([[0.0], np.cumsum(0.5 * (fill[1:, 10] + fill[:-1, 10]) * np.diff(t))]) \
        if fill.shape[1] > 10 else None
    if vin is not None:
        ax.plot(t, 100 * np.minimum(vin / lat.cavity_volume, 1.0), "k--", lw=0.8,
                label="ideal: poured volume / cavity volume (Q t / V)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("filled (%)")
    ax.legend(fontsize=8)
    ax.set_title(f"Fill curve, dx = {lat.dx * 1e3:g} mm\nMade by: {cmd}", fontsize=9)
    fig.savefig(out / "fill_curve.png", dpi=100)
    plt.close(fig)

    # last to fill: the casting's surface
    summary_lt = {}
    try:
        arr = read_arrival(out)
    except Exception:
        arr = None
    if arr is not None and len(arr):
        surf = casting_surface(lat, arr)
        sel = arr[surf]
        got = sel[:, 5] >= 0
        fig, axs = _view_grid(plt, lat, views, 2, 5.5)
        vmaxa = float(sel[got, 5].max()) if got.any() else 1.0
        for r, (h, v, d) in enumerate(views):
            for c, side in enumerate(("near", "far")):
                ax = axs[r, c]
                o = np.argsort(-sel[:, 2 + d]) if side == "near" else np.argsort(sel[:, 2 + d])
                p = sel[o]
                g = p[:, 5] >= 0
                ax.scatter(p[~g, 2 + h] / s, p[~g, 2 + v] / s, c="red", s=ms * 2, marker="x",
                           linewidths=0.6, label="never reached")
                im = ax.scatter(p[g, 2 + h] / s, p[g, 2 + v] / s, c=p[g, 5], s=ms * 2,
                                marker="s", cmap="viridis", vmin=0, vmax=vmaxa, linewidths=0)
                ax.set_title(f"seen from the {side} side ({'-' if side == 'near' else '+'}"
                             f"{AXES[d]})", fontsize=9)
                _label(ax, h, v, units)
        fig.colorbar(im, ax=axs, label="first arrival of metal (s)", shrink=0.8)
        fig.suptitle(f"Last to fill: first arrival on the casting's surface (first wall layer). "
                     f"Made by: {cmd}", fontsize=9)
        fig.savefig(out / "last_to_fill.png", dpi=100)
        plt.close(fig)
        if got.any():
            k = int(np.argmax(np.where(got, sel[:, 5], -1)))
            summary_lt = {"position": (sel[k, 2:5] / s).tolist(), "time": float(sel[k, 5])}
        surface_never = int((~got).sum())
        surface_n = int(len(sel))
    else:
        surface_never = surface_n = None

    # entrainment risk
    first, risk = hist["first"], hist["risk"]
    cast = lat.casting
    filled = cast & (first >= 0)
    risk_frac = float((risk & cast).sum() / max(int(cast.sum()), 1))
    fig = plt.figure(figsize=(5.0 + 4.0 * len(views), 3.8), constrained_layout=True)
    gs = fig.add_gridspec(1, 1 + len(views))
    ax = fig.add_subplot(gs[0, 0])
    ax.plot(t, 100 * fill[:, 4], lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"casting's free surface faster than {vcrit:g} m/s (%)")
    ax.set_title("Entrainment risk (compute sphcast/fill)", fontsize=9)
    for c, (h, v, d) in enumerate(views):
        ax = fig.add_subplot(gs[0, 1 + c])
        _background(ax, lat, h, v, s)
        img, ext = _projection(lat, filled, h, v, risk[filled].astype(float), how="mean")
        im = ax.imshow(100 * img, extent=[e / s for e in ext], origin="lower", cmap="Reds",
                       vmin=0, vmax=100, interpolation="nearest")
        ax.set_title(f"filled under risk, through {AXES[d]} (%)", fontsize=9)
        _label(ax, h, v, units)
    fig.colorbar(im, ax=fig.axes[1:], label="% of the column filled with a fast front",
                 shrink=0.8)
    fig.suptitle(f"{100 * risk_frac:.0f} % of the casting filled under a free surface faster "
                 f"than {vcrit:g} m/s. Made by: {cmd}", fontsize=9)
    fig.savefig(out / "risk.png", dpi=100)
    plt.close(fig)

    # the summary
    tl = float(times[-1])
    last_vol = {}
    if filled.any():
        k = int(np.argmax(np.where(filled, first, -1)))
        last_vol = {"position": (lat.sites[k] / s).tolist(), "time": float(first[k])}
    never = cast & (first < 0)
    cfill = fill[:, 11] if fill.shape[1] > 11 else None
    full_at = None
    if cfill is not None:
        kk = np.flatnonzero(cfill >= (meta.get("end_full") or 0.99))
        full_at = float(t[kk[0]]) if len(kk) else None
    k99 = np.flatnonzero(fill[:, 1] >= 0.99)
    vm = hist["vmax"]
    smry = {
        "case": meta["case"], "units": units, "dx": lat.dx,
        "ranks": meta.get("ranks"), "wall_s": meta.get("wall_s"),
        "lammps_s": loop_time(out / "log.lammps"),
        "cavity_volume": lat.cavity_volume, "casting_volume": lat.casting_volume,
        "ideal_fill_time": meta["ideal_fill_time"],
        "casting_full_time": full_at,
        "casting_full_fraction": meta.get("end_full") or 0.99,
        "fill_time_99": float(t[k99[0]]) if len(k99) else None,
        "final_time": float(t[-1]), "final_fill": float(fill[-1, 1]),
        "final_casting_fill": float(cfill[-1]) if cfill is not None else None,
        "mass_inside": float(fill[-1, 2]), "mass_injected": float(fill[-1, 6]),
        "mass_balance": float(fill[-1, 2] / fill[-1, 6]) if fill[-1, 6] > 0 else None,
        "max_outside": int(fill[:, 5].max()), "final_outside": int(fill[-1, 5]),
        "max_depth_dx": hist["depth"],
        "last_to_fill_surface": summary_lt,
        "casting_surface_particles": surface_n,
        "casting_surface_never_reached": surface_never,
        "last_filled_location": last_vol,
        "casting_sites": int(cast.sum()),
        "casting_sites_never_filled": int(never.sum()),
        "vcrit": vcrit,
        "max_surface_speed": {"value": vm[0],
                              "position": (np.asarray(vm[1]) / s).tolist() if vm[1] else None,
                              "time": vm[2]},
        "max_frac_fast": float(fill[:, 4].max()),
        "risk_volume_fraction": risk_frac,
        "frames": len(frames), "last_frame_time": tl,
        "instants": [{"time": float(times[k]), "casting_fraction": float(cfrac[k]),
                      "surface_height_range": surface_range(lat, frames[k])}
                     for k in inst],
        "views": ["".join(AXES[a] for a in vw[:2]) for vw in views],
    }
    if (out / "thermal.txt").exists():
        th = np.loadtxt(out / "thermal.txt", ndmin=2)
        fs = frames[-1].get("f_therm[2]")
        smry["thermal"] = {"T_min_final": float(th[-1, 2]), "fs_max": float(th[:, 4].max()),
                           "stopped_final": int(th[-1, 6]),
                           "misrun": bool(never.any() and fs is not None
                                          and np.any(fs >= meta.get("fs_stop", 0.5)))}
        if meta.get("liquidus") is not None:
            below = meta["liquidus"] + meta.get("cold_shut_margin", 10.0)
            cs = cold_shut_sites(lat, first, hist["t_arrival"], below)
            ta = hist["t_arrival"][cast & (first >= 0)]
            smry["thermal"]["cold_shut_below"] = below
            smry["thermal"]["cold_shut_sites"] = int(cs.sum())
            smry["thermal"]["cold_shut_fraction"] = float(cs.sum() / max(int(cast.sum()), 1))
            smry["thermal"]["front_T_min"] = float(np.nanmin(ta)) if np.isfinite(ta).any() else None
            if cs.any():
                k = int(np.flatnonzero(cs)[np.nanargmin(hist["t_arrival"][cs])])
                smry["thermal"]["coldest_cold_shut"] = {
                    "position": (lat.sites[k] / s).tolist(),
                    "temperature": float(hist["t_arrival"][k]), "time": float(first[k])}
    if (out / "probes.txt").exists() and meta.get("probes"):
        smry["probes"] = probe_answers(out, meta, lat.scale)
    from .vtk import write_series

    smry["paraview"] = write_series(out, frames, times, lat, hist, arr, meta)
    write_atomic(out / "summary.json", json.dumps(smry, indent=1) + "\n")
    write_report(out, smry, meta)
    return smry


def _pos(p, units):
    return "(" + ", ".join(f"{a:.4g}" for a in p) + f") {units}" if p else "none"


def write_report(out: Path, s: dict, meta: dict) -> None:
    u = s["units"]
    lt, lv, vm = s["last_to_fill_surface"], s["last_filled_location"], s["max_surface_speed"]
    def f(x, fmt="{:.3f} s"):
        return "n/a" if x is None else fmt.format(x)
    lines = [
        f"# Casting report: {s['case']}",
        "",
        f"Made by: `{meta.get('command', 'sphcast fill')}` on {meta.get('date', '')}; "
        f"dx = {s['dx'] * 1e3:g} mm, {s['ranks']} rank(s), wall time "
        f"{f(s['wall_s'], '{:.0f} s')} (LAMMPS' runs {s['lammps_s']:.0f} s).",
        "",
        "| answer | value |",
        "|---|---|",
        f"| casting {100 * s['casting_full_fraction']:g} % full at | {f(s['casting_full_time'])} "
        f"(the pour's ideal time for the whole cavity: {s['ideal_fill_time']:.3f} s) |",
        f"| cavity 99 % full at | {f(s['fill_time_99'])} |",
        f"| last to fill, casting surface | {_pos(lt.get('position'), u)} at "
        f"{f(lt.get('time'))}; {s['casting_surface_never_reached']} of "
        f"{s['casting_surface_particles']} surface particles never reached |",
        f"| last filled, casting volume | {_pos(lv.get('position'), u)} at {f(lv.get('time'))};"
        f" {s['casting_sites_never_filled']} of {s['casting_sites']} sites never filled |",
        f"| fastest free surface in the casting | {f(vm['value'], '{:.2f}')} m/s at "
        f"{_pos(vm['position'], u)}, t = {f(vm['time'])} (vcrit {s['vcrit']:g} m/s) |",
        f"| casting filled under risk (front faster than vcrit) | "
        f"{100 * s['risk_volume_fraction']:.0f} % of its volume |",
        f"| mass inside / injected | {s['mass_inside']:.6g} / {s['mass_injected']:.6g} kg "
        f"({f(s['mass_balance'], '{:.4f}')}) |",
        f"| particles outside the mould | {s['final_outside']} at the end, "
        f"{s['max_outside']} at most (past the first wall layer's plane); the deepest "
        f"{s['max_depth_dx']:.2f} dx from the cavity's sites (1.0: that plane) |",
    ]
    for g in s.get("probes", []):
        wet = "never wet" if g["t_wet"] is None else (
            f"first wet at {f(g['t_wet'])} s, covered from "
            + ("-" if g["t_covered"] is None else f"{f(g['t_covered'])} s"))
        lines.append(f"| gauge {g['name']} at {_pos(g['at'], u)} | {wet}; p max "
                     f"{g['p_max']:.4g} Pa at {f(g['t_p_max'])} s; speed max {g['v_max']:.3g} m/s |")
    if "thermal" in s:
        th = s["thermal"]
        lines.append(f"| misrun (casting not full and metal stopped) | {th['misrun']} "
                     f"(T min {th['T_min_final']:.0f} C, fs max {th['fs_max']:.2f}) |")
        if "cold_shut_sites" in th:
            at = th.get("coldest_cold_shut")
            where = (f"; the coldest at {_pos(at['position'], u)}, {at['temperature']:.0f} C "
                     f"at {f(at['time'])} s" if at else "")
            lines.append(f"| cold-shut candidates (fronts meeting below "
                         f"{th['cold_shut_below']:.0f} C) | {th['cold_shut_sites']} sites "
                         f"({100 * th['cold_shut_fraction']:.1f} % of the casting){where} |")
    lines += ["",
              "Risk: a casting site is filled under risk when the metal reaching it has a free "
              f"surface faster than vcrit = {s['vcrit']:g} m/s (Campbell's critical meniscus "
              "speed: oxide films fold into the metal).",
              "",
              "![fill sequence](fill_sequence.png)", "", "![fill curve](fill_curve.png)", "",
              "![last to fill](last_to_fill.png)", "", "![risk](risk.png)", "",
              "ParaView / OVITO: open `paraview/metal.pvd` (the metal, a time series) and "
              "`paraview/mould.vtu` (the wall particles with their first-arrival time).", ""]
    write_atomic(out / "report.md", "\n".join(lines))


def read_probes(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """fix ave/time mode vector output of compute sphcast/probe: (steps, values[block, gauge,
    6]) with the columns p, vx, vy, vz, rho, Shepard sum."""
    steps, blocks, cur = [], [], None
    for line in Path(path).read_text().splitlines():
        w = line.split()
        if not w or w[0].startswith("#"):
            continue
        if len(w) == 2:
            cur = []
            steps.append(int(w[0]))
            blocks.append(cur)
        elif cur is not None and len(w) == 7:
            cur.append([float(a) for a in w[1:]])
    n = min((len(b) for b in blocks), default=0)
    good = [k for k, b in enumerate(blocks) if len(b) == n]
    return np.array([steps[k] for k in good]), np.array([blocks[k] for k in good]).reshape(-1, n, 6)


def probe_answers(out: Path, meta: dict, scale: float) -> list[dict]:
    """Per gauge of [probes] (its position in the case's units, `scale` metres each): when
    the metal first reached it (Shepard sum >= 1/2: a splash counts), when it was covered for
    good (wet in every later sample; None if it is dry at the end), its largest pressure (Pa)
    and when, its largest speed, its last pressure. Times from the log's thermo rows."""
    from ..io import read_thermo

    steps, vals = read_probes(out / "probes.txt")
    st, tt = [], []
    for cols, rows in read_thermo(out / "log.lammps"):
        if "Step" in cols and "Time" in cols:
            i, j = cols.index("Step"), cols.index("Time")
            st += [r[i] for r in rows]
            tt += [r[j] for r in rows]
    order = np.argsort(st, kind="stable")
    times = np.interp(steps, np.asarray(st)[order], np.asarray(tt)[order]) if st else steps * 0.0
    res = []
    for k, g in enumerate(meta["probes"]):
        if vals.shape[0] == 0:
            break
        p, v, S = vals[:, k, 0], np.linalg.norm(vals[:, k, 1:4], axis=1), vals[:, k, 5]
        wet = np.nonzero(S >= 0.5)[0]
        dry = np.nonzero(S < 0.5)[0]
        covered = (dry[-1] + 1 if len(dry) else 0) if len(wet) and wet[-1] == len(S) - 1 else None
        im = int(np.argmax(p))
        res.append({"name": g["name"], "at": [a / scale for a in g["at"]],
                    "t_wet": float(times[wet[0]]) if len(wet) else None,
                    "t_covered": float(times[covered]) if covered is not None else None,
                    "p_max": float(p[im]), "t_p_max": float(times[im]),
                    "v_max": float(v.max()), "p_final": float(p[-1])})
    return res

