"""The mould of a case in the simulation's frame: the STL in metres (units, transform), its
particles (``sphcast.casting.mould``), the casting's lattice cells, and the checks a case must pass
before it runs (size against units and dx, the inlet on the surface pointing in, the casting
inside the mould, at least 3 particles across every section).

Everything here is in metres; messages give positions in the case file's units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mould import Mould, MouldError, build_mould, load_cavity, merge_boxes
from .case import G, Case, CaseError

#: Largest mould extent in particle spacings a case may have (and smallest).
MAX_CELLS_ACROSS = 3000
#: A plausible casting mould is between these sizes (m); outside: the units are wrong.
SIZE_RANGE = (0.003, 20.0)
#: Clusters of at least this many interior sites thinner than 3 particles are an error.
THIN_CLUSTER = 4


@dataclass
class Geometry:
    case: Case
    mesh: object                  # trimesh.Trimesh, metres, simulation frame
    mould: Mould                  # wall particles, interior sites
    casting_site: np.ndarray      # (n_interior,) bool: the site belongs to the casting
    cavity_volume: float          # m^3 (the mesh's)
    casting_volume: float         # m^3 (casting sites x dx^3, or the cavity's)
    casting_height: float         # m, along -gravity
    drop_height: float            # m, from the inlet down to the lowest point of the cavity
    inlet_area: float             # m^2

    @property
    def dx(self) -> float:
        return self.case.dx

    def fmt(self, x) -> str:
        return fmt_pos(self.case, x)

    def casting_boxes(self):
        """The casting's cells merged into boxes ((lo, hi), m)."""
        m = self.mould
        ijk = m.interior_ijk[self.casting_site]
        lo = ijk.min(axis=0)
        shape = tuple(ijk.max(axis=0) - lo + 1)
        grid = np.zeros(shape, bool)
        grid[tuple((ijk - lo).T)] = True
        return [(m.origin + (lo + np.array(a)) * m.dx, m.origin + (lo + np.array(b)) * m.dx)
                for a, b in merge_boxes(grid)]


def fmt_pos(case: Case, x) -> str:
    """A position (m) in the case file's units, for messages."""
    s = case.scale
    return "(" + ", ".join(f"{a / s:.4g}" for a in np.asarray(x)) + f") {case.units}"


def _transform(case: Case):
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", case.rotate, degrees=True).as_matrix()
    T[:3, 3] = case.translate
    S = np.eye(4)
    S[:3, :3] *= case.scale
    return T @ S


def load_mesh(case: Case, path=None, key: str = "[mould] stl"):
    """The STL in metres in the simulation's frame; CaseError naming the key otherwise."""
    p = path or case.stl
    try:
        mesh = load_cavity(p)
    except MouldError as e:
        raise CaseError(f"{key}: {p.name}: {e}") from None
    mesh.apply_transform(_transform(case))
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def inlet_points(case: Case) -> np.ndarray:
    """The inlet's lattice points on its plane (m), as fix sphcast/inlet lays them: a
    rectangle's floor(S/dx) points per side centred, a disc's (i + 1/2) dx offsets inside."""
    dx = case.dx
    n = np.asarray(case.normal)
    c = np.asarray(case.centre)
    if case.shape == "rectangle":
        ax = int(np.argmax(np.abs(n)))
        t1, t2 = [k for k in range(3) if k != ax]
        e1, e2 = np.eye(3)[t1], np.eye(3)[t2]
        n1, n2 = (max(int(math.floor(s / dx + 1e-9)), 1) for s in case.size)
        a = (np.arange(n1) - (n1 - 1) / 2) * dx
        b = (np.arange(n2) - (n2 - 1) / 2) * dx
    else:
        h = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(n, h)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        R = case.size[0] / 2
        k = int(math.ceil(R / dx)) + 1
        a = b = (np.arange(-k, k) + 0.5) * dx
    P = c + a[:, None, None] * e1 + b[None, :, None] * e2
    P = P.reshape(-1, 3)
    if case.shape == "disc":
        r = np.linalg.norm(np.cross(P - c, n), axis=1)
        P = P[r <= case.size[0] / 2 + 1e-9]
    return P


def inlet_area(case: Case) -> float:
    if case.shape == "rectangle":
        return case.size[0] * case.size[1]
    return math.pi * case.size[0] ** 2 / 4


def opening_mask(case: Case):
    """The wall sites to remove for the inlet: beyond its plane (outward), within its
    footprint (the rectangle or disc, grown by 1e-6 dx)."""
    n = np.asarray(case.normal)
    c = np.asarray(case.centre)
    eps = 1e-6 * case.dx

    def mask(xs):
        d = xs - c
        s = -(d @ n)                          # height above the plane, outward
        lateral = d + s[:, None] * n          # the offset in the plane
        if case.shape == "rectangle":
            ax = int(np.argmax(np.abs(n)))
            t1, t2 = [k for k in range(3) if k != ax]
            inside = ((np.abs(lateral[:, t1]) <= case.size[0] / 2 + eps)
                      & (np.abs(lateral[:, t2]) <= case.size[1] / 2 + eps))
        else:
            inside = np.linalg.norm(lateral, axis=1) <= case.size[0] / 2 + eps
        return inside & (s >= -eps)

    return mask


def check_size(case: Case, mesh) -> None:
    ext = mesh.extents
    big = float(ext.max())
    lo, hi = SIZE_RANGE
    if not lo <= big <= hi:
        other = "mm" if case.units == "m" else "m"
        raise CaseError(f"[mould] units: \"{case.units}\" makes the mould {big:.4g} m across; "
                        f"a mould is {lo * 1e3:g} mm to {hi:g} m: is the STL in {other}?")
    if big / case.dx > MAX_CELLS_ACROSS:
        raise CaseError(f"[run] dx: {case.dx:g} m is {big / case.dx:.0f} spacings across the "
                        f"{big:.4g} m mould (at most {MAX_CELLS_ACROSS}): dx is in metres")
    if float(ext.min()) / case.dx < 3:
        raise CaseError(f"[run] dx: {case.dx:g} m leaves fewer than 3 particles across the "
                        f"mould ({ext.min():.4g} m thin): dx is in metres")


def check_inlet(case: Case, mesh, geo_fmt) -> None:
    """The inlet lies on the mould's surface, points into it, and fits in the opening."""
    import trimesh

    dx = case.dx
    c = np.asarray(case.centre)
    n = np.asarray(case.normal)
    _, dist, _ = trimesh.proximity.closest_point(mesh, c[None])
    if dist[0] > 0.25 * dx:
        raise CaseError(f"[pour] centre: {geo_fmt(c)} is {dist[0] / case.scale:.4g} "
                        f"{case.units} from the mould's surface: the inlet must lie on it (an "
                        "opening such as the sprue's top)")
    inward, outward = c + 0.5 * dx * n, c - 0.5 * dx * n
    ins = mesh.contains(np.array([inward, outward]))
    if not ins[0] or ins[1]:
        raise CaseError(f"[pour] normal: {[round(float(a), 6) for a in n]} points out of the mould at "
                        f"{geo_fmt(c)}: it is the direction the metal enters, into the cavity")
    pts = inlet_points(case)
    if len(pts) == 0:
        raise CaseError(f"[pour] size: the inlet holds no particle at dx = {dx:g} m")
    inside = mesh.contains(pts + 0.5 * dx * n)
    if not inside.all():
        k = int((~inside).sum())
        raise CaseError(f"[pour] size: {k} of the inlet's {len(pts)} particles at dx = {dx:g} "
                        f"m lie outside the cavity: the inlet is larger than the opening at "
                        f"{geo_fmt(c)}")


def check_thin(case: Case, mould: Mould, geo_fmt) -> None:
    """At least 3 particles across every section: the interior sites a 3 x 3 x 3 block of
    sites cannot cover (morphological opening) in clusters of THIN_CLUSTER or more."""
    from scipy import ndimage

    ijk = mould.interior_ijk
    lo = ijk.min(axis=0) - 2
    grid = np.zeros(tuple(ijk.max(axis=0) - lo + 3), bool)
    grid[tuple((ijk - lo).T)] = True
    opened = ndimage.binary_opening(grid, structure=np.ones((3, 3, 3), bool))
    thin = grid & ~opened
    if not thin.any():
        return
    lab, n = ndimage.label(thin, structure=np.ones((3, 3, 3), bool))
    sizes = ndimage.sum(thin, lab, index=np.arange(1, n + 1))
    big = int(np.argmax(sizes))
    if sizes[big] < THIN_CLUSTER:
        return
    pos = np.argwhere(lab == big + 1)
    where = mould.origin + (pos.mean(axis=0) + lo + 0.5) * case.dx
    raise CaseError(f"[run] dx: {case.dx:g} m leaves fewer than 3 particles across the section "
                    f"near {geo_fmt(where)} ({int(sizes[big])} sites there): use a smaller dx")


def casting_sites(case: Case, mould: Mould, geo_fmt) -> np.ndarray:
    pts = mould.interior
    c = case.casting
    if c.whole_cavity:
        return np.ones(len(pts), bool)
    if c.stl is not None:
        cm = load_mesh(case, c.stl, "[mould.casting] stl")
        sel = cm.contains(pts)
        vol = abs(cm.volume)
        what = f"stl {c.stl.name}"
    else:
        sel = np.zeros(len(pts), bool)
        vol = 0.0
        for b in c.boxes:
            b = np.asarray(b).reshape(3, 2)
            sel |= np.all((pts >= b[:, 0]) & (pts <= b[:, 1]), axis=1)
            vol += float(np.prod(b[:, 1] - b[:, 0]))
        what = "boxes" if len(c.boxes) > 1 else "box"
    got = sel.sum() * case.dx ** 3
    if got == 0:
        raise CaseError(f"[mould.casting] {what}: lies outside the mould (no cavity site in it)")
    if got < 0.8 * vol:
        raise CaseError(f"[mould.casting] {what}: only {100 * got / vol:.0f} % of it lies in "
                        "the mould's cavity: the casting must be inside the mould")
    return sel


def build(case: Case) -> Geometry:
    """Load, check and lattice the mould of a case (CaseError on any problem)."""
    mesh = load_mesh(case)
    check_size(case, mesh)
    def fmt(x):
        return fmt_pos(case, x)

    check_inlet(case, mesh, fmt)
    try:
        mould = build_mould(mesh, case.dx, case.layers, open_masks=[opening_mask(case)])
    except MouldError as e:
        raise CaseError(f"[run] dx: {e}") from None
    if mould.n_opened == 0:
        raise CaseError(f"[pour] centre: no wall particle is removed for the inlet at "
                        f"{fmt(case.centre)}: it is not on an outer face of the mould")
    check_thin(case, mould, fmt)
    if case.probes:
        inside = mesh.contains(np.array([p for _, p in case.probes]))
        for (name, p), ok in zip(case.probes, inside):
            if not ok:
                raise CaseError(f"[probes] points: {name} at {fmt(p)} is not inside the mould")
    cs = casting_sites(case, mould, fmt)
    up = -np.asarray(case.gravity)
    hts = mould.interior[cs] @ up
    low = float((mesh.vertices @ up).min())
    drop = max(float(np.asarray(case.centre) @ up) - low, 0.0)
    vol = float(round(abs(mesh.volume), 15))
    return Geometry(case=case, mesh=mesh, mould=mould, casting_site=cs,
                    cavity_volume=float(f"{vol:.7g}"),   # an STL is float32: 7 digits
                    casting_volume=float(f"{cs.sum() * case.dx ** 3:.9g}"),
                    casting_height=float(hts.max() - hts.min() + case.dx), drop_height=drop,
                    inlet_area=inlet_area(case))


def sound_speed(geo: Geometry) -> tuple[float, str]:
    """c0 (m/s) and how it was chosen: the case's, or 10 x the largest speed the pour
    gives, max(inlet speed, sqrt(2 g H)) with H the drop from the inlet to the cavity's
    lowest point, times the numerics preset's factor."""
    case = geo.case
    fac = case.numerics_settings()["c0_factor"]
    if case.c0 is not None:
        return case.c0, "given"
    vin = inlet_speed(geo)
    vdrop = math.sqrt(2 * G * geo.drop_height)
    c0 = 10.0 * max(vin, vdrop) * fac
    return c0, (f"10 x max(inlet {vin:.3g} m/s, sqrt(2 g H) = {vdrop:.3g} m/s with H = "
                f"{geo.drop_height:.4g} m)" + (f" x {fac:g} ({case.numerics})" if fac != 1 else ""))


def inlet_speed(geo: Geometry) -> float:
    case = geo.case
    if case.rate_kind == "velocity":
        return case.rate
    q = case.rate if case.rate_kind in ("flow", "head") else max(q for _, q in case.table)
    return q / geo.inlet_area


def pour_volume(geo: Geometry) -> float:
    return geo.case.stop_volume or geo.cavity_volume


def ideal_fill_time(geo: Geometry) -> float:
    """The time the pour needs to bring in the pour volume (s): V/Q for a constant rate; the
    table's integral; for a falling head an upper bound, V / (Q sqrt(1 - Hc/Hb))."""
    case = geo.case
    V = pour_volume(geo)
    if case.stop_time:
        return case.stop_time
    if case.rate_kind == "flow":
        return V / case.rate
    if case.rate_kind == "velocity":
        return V / (case.rate * geo.inlet_area)
    if case.rate_kind == "head":
        r = max(1.0 - geo.casting_height / case.head, 0.05)
        return V / (case.rate * math.sqrt(r))
    acc = 0.0
    tab = case.table
    for (t0, q0), (t1, q1) in zip(tab, tab[1:]):
        dv = 0.5 * (q0 + q1) * (t1 - t0)
        if acc + dv >= V:
            # within the segment: solve the trapezoid for the time
            a = 0.5 * (q1 - q0) / (t1 - t0)
            need = V - acc
            if abs(a) < 1e-30:
                return t0 + need / q0
            return t0 + (-q0 + math.sqrt(q0 * q0 + 4 * a * need)) / (2 * a)
        acc += dv
    last = tab[-1][1]
    if last <= 0:
        return tab[-1][0]
    return tab[-1][0] + (V - acc) / last
