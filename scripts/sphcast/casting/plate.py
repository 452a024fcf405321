"""The bottom-gated vertical plate of the paper (docs/model.md; the paper's sections 5-6).

The paper's figure with the exact dimensions is not in its text; this module builds the
reconstruction stated in docs/model.md ("The paper's plate") from NAMED dimensions, so that every
number of the geometry is written down once (here) and documented in
``inputs/casting/plate/README.md``.

The cavity (casting + running system) is the union of five boxes, made with trimesh and the
manifold3d boolean engine so that the result is one watertight mesh:

* the plate, ``plate_width`` (x) x ``plate_thickness`` (y) x ``plate_height`` (z), standing
  vertically, its left-front-bottom corner at x = 0, y = 0, z = runner_height + gate_height;
* the ingate, ``gate_width`` x ``gate_thickness`` x ``gate_height``, centred under the
  middle of the plate's bottom edge;
* the runner, ``runner_height`` high and ``runner_thickness`` thick, on the floor z = 0,
  from the ingate's left edge (its dead end lies under the ingate) to the sprue;
* the sprue, ``sprue_width`` (x) x ``sprue_depth`` (y) x ``sprue_height`` (z), standing on
  the floor z = 0 at ``sprue_gap`` to the right of the plate, centred on the plate's
  mid-plane y = plate_thickness / 2; its top face is the inlet.

Arguments are in millimetres; the mesh is in metres (SI, ``unit`` = 1e-3 m per mm). The
boxes are made to overlap their neighbours by ``overlap`` mm inside the neighbour, so that
the booleans never work on faces that only touch; the overlap lies inside the neighbouring
box, so the union's volume is exactly the sum of the disjoint parts
(:func:`parts_volume_mm3`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Named dimensions in mm (docs/model.md, "The paper's plate"; the choices not given there are marked).
DEFAULTS: dict[str, float] = {
    "plate_width": 100.0,      # x, reconstruction
    "plate_height": 40.0,      # z, reconstruction
    "plate_thickness": 6.0,    # y, the paper ("wall thickness about 6 mm")
    "gate_width": 8.0,         # x, reconstruction
    "gate_thickness": 6.0,     # y, reconstruction
    "gate_height": 4.0,        # z, chosen: runner top to plate bottom
    "runner_height": 8.0,      # z, reconstruction
    "runner_thickness": 6.0,   # y, reconstruction
    "sprue_width": 10.0,       # x, reconstruction
    "sprue_depth": 10.0,       # y, reconstruction
    "sprue_height": 90.0,      # z, chosen: its top 38 mm above the plate top (the head)
    "sprue_gap": 6.0,          # x, chosen: mould between the plate's right edge and the sprue
}

#: Overlap (mm) of the boxes into their neighbours for the boolean union.
OVERLAP_MM = 1.0


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in mm: ``lo`` and ``hi`` corners."""

    name: str
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    @property
    def extents(self) -> np.ndarray:
        return np.asarray(self.hi, float) - np.asarray(self.lo, float)

    @property
    def volume(self) -> float:
        return float(np.prod(self.extents))

    def metres(self) -> list[float]:
        """``[xlo, xhi, ylo, yhi, zlo, zhi]`` in metres (each the float nearest the decimal
        value: 0.009, not 0.009000000000000001)."""
        return [float(v) / 1000.0 for a in range(3) for v in (self.lo[a], self.hi[a])]


def named_dimensions(what: str, defaults: dict[str, float], dims: dict, zero_ok=(),
                     any_sign=()) -> dict[str, float]:
    """``defaults`` updated with ``dims`` (mm), checked: an unknown name or a size that is not
    positive (``zero_ok``: may be 0; ``any_sign``: an offset, any value) raises ValueError
    naming ``what`` (the plate, the step plate) and the words."""
    unknown = sorted(set(dims) - set(defaults))
    if unknown:
        raise ValueError(f"unknown {what} dimension(s): {', '.join(unknown)} "
                         f"(known: {', '.join(defaults)})")
    d = dict(defaults)
    d.update({k: float(v) for k, v in dims.items()})
    bad = [k for k, v in d.items()
           if k not in any_sign and not (v > 0.0 or (k in zero_ok and v >= 0.0))]
    if bad:
        raise ValueError(f"{what} dimension(s) must be positive: {', '.join(bad)}")
    return d


def dimensions(**dims: float) -> dict[str, float]:
    """The full set of named dimensions (mm): the defaults updated with ``dims``.

    Unknown names and non-positive values raise ValueError."""
    d = named_dimensions("plate", DEFAULTS, dims, zero_ok=("sprue_gap",))
    if d["gate_width"] > d["plate_width"]:
        raise ValueError("gate_width must not exceed plate_width")
    for k in ("gate_thickness", "runner_thickness"):
        if d[k] > d["plate_thickness"]:
            raise ValueError(f"{k} must not exceed plate_thickness")
    if d["runner_thickness"] > d["sprue_depth"]:
        raise ValueError("runner_thickness must not exceed sprue_depth")
    if d["sprue_height"] < d["runner_height"]:
        raise ValueError("sprue_height must not be below runner_height")
    return d


def parts(**dims: float) -> list[Box]:
    """The four disjoint parts (mm, touching, not overlapping): plate, ingate, runner, sprue."""
    d = dimensions(**dims)
    W, H, T = d["plate_width"], d["plate_height"], d["plate_thickness"]
    zg = d["runner_height"]                  # ingate bottom = runner top
    zp = zg + d["gate_height"]               # plate bottom
    yc = T / 2.0                             # mid-plane of the plate
    xg0 = W / 2.0 - d["gate_width"] / 2.0
    xg1 = W / 2.0 + d["gate_width"] / 2.0
    xs0 = W + d["sprue_gap"]
    xs1 = xs0 + d["sprue_width"]
    tg, tr, ts = d["gate_thickness"] / 2, d["runner_thickness"] / 2, d["sprue_depth"] / 2
    return [
        Box("plate", (0.0, 0.0, zp), (W, T, zp + H)),
        Box("ingate", (xg0, yc - tg, zg), (xg1, yc + tg, zp)),
        Box("runner", (xg0, yc - tr, 0.0), (xs0, yc + tr, zg)),
        Box("sprue", (xs0, yc - ts, 0.0), (xs1, yc + ts, d["sprue_height"])),
    ]


def parts_volume_mm3(**dims: float) -> float:
    """Sum of the parts' volumes (mm^3): the cavity (metal) volume."""
    return float(sum(b.volume for b in parts(**dims)))


def cavity_volume(**dims: float) -> float:
    """The cavity (metal) volume in m^3."""
    return parts_volume_mm3(**dims) * 1e-9


def head_fill_time(q: float, hb: float, **dims: float) -> float:
    """The fill time (s) of the deck's falling-head pour (in.plate ``-var pour head``): the
    inlet's rate is q sqrt(1 - hm/hb), hm the metal's mean level in the plate above its
    bottom (m). The running system below the plate (runner, ingate, the sprue's foot) fills at
    q; then the level rises in the plate and in the sprue beside it, their sections together
    A, from 0 to the plate's height Hp in 2 A hb / q (1 - sqrt(1 - Hp/hb)); then the sprue above
    the plate fills at the last rate, q sqrt(1 - Hp/hb). (The level in the sprue stands above
    the plate's by the gating's loss; the sum of the three is what that lead does not
    change.)"""
    d = dimensions(**dims)
    hp = d["plate_height"] * 1e-3
    if not hb > hp:
        raise ValueError(f"head {hb} m must be above the plate's top ({hp} m)")
    a = (d["plate_width"] * d["plate_thickness"] + d["sprue_width"] * d["sprue_depth"]) * 1e-6
    plate_top = (d["runner_height"] + d["gate_height"] + d["plate_height"]) * 1e-3
    v_top = d["sprue_width"] * d["sprue_depth"] * 1e-6 * (d["sprue_height"] * 1e-3 - plate_top)
    v_low = cavity_volume(**dims) - a * hp - v_top
    r = (1.0 - hp / hb) ** 0.5
    return v_low / q + 2.0 * a * hb / q * (1.0 - r) + v_top / (q * r)


def inlet_patch(**dims: float) -> dict:
    """The inlet, the sprue's top face, in metres.

    Returns a dict: ``centre`` (x, y, z), ``size`` (sx, sy) of the rectangle in x and y,
    ``lo``/``hi`` corners of the rectangle, ``area`` (m^2), ``normal`` the cavity's
    outward normal there (0, 0, 1), ``inflow`` the direction the metal enters (0, 0, -1),
    and ``cavity_volume`` (m^3)."""
    sprue = parts(**dims)[3]
    lo, hi = np.asarray(sprue.lo) * 1e-3, np.asarray(sprue.hi) * 1e-3
    centre = ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2])
    size = (hi[0] - lo[0], hi[1] - lo[1])
    return {
        "centre": tuple(float(v) for v in centre),
        "size": tuple(float(v) for v in size),
        "lo": (float(lo[0]), float(lo[1]), float(hi[2])),
        "hi": (float(hi[0]), float(hi[1]), float(hi[2])),
        "area": float(size[0] * size[1]),
        "normal": (0.0, 0.0, 1.0),
        "inflow": (0.0, 0.0, -1.0),
        "cavity_volume": cavity_volume(**dims),
    }


def _build_boxes(d: dict[str, float]) -> list[Box]:
    """The parts grown by OVERLAP_MM into their neighbours (the growth stays inside them)."""
    ov = OVERLAP_MM
    plate, gate, runner, sprue = parts(**d)
    gate_ov = min(ov, d["plate_height"], d["runner_height"])
    gate = Box("ingate", (gate.lo[0], gate.lo[1], gate.lo[2] - gate_ov),
               (gate.hi[0], gate.hi[1], gate.hi[2] + gate_ov))
    run_ov = min(ov, d["sprue_width"])
    runner = Box("runner", runner.lo, (runner.hi[0] + run_ov, runner.hi[1], runner.hi[2]))
    return [plate, gate, runner, sprue]


def make_plate(unit: float = 1e-3, **dims: float):
    """The cavity of the bottom-gated plate as one watertight :class:`trimesh.Trimesh`.

    ``dims`` are named dimensions in mm (see :data:`DEFAULTS`); ``unit`` is the mesh's
    length per mm (1e-3: metres)."""
    import trimesh

    d = dimensions(**dims)
    boxes = []
    for b in _build_boxes(d):
        m = trimesh.creation.box(extents=b.extents * unit)
        m.apply_translation((np.asarray(b.lo) + np.asarray(b.hi)) / 2.0 * unit)
        boxes.append(m)
    mesh = trimesh.boolean.union(boxes, engine="manifold")
    mesh.merge_vertices()
    if not mesh.is_watertight or not mesh.is_winding_consistent or mesh.volume <= 0:
        raise RuntimeError("plate union is not a closed, consistently oriented mesh")
    return mesh


def summary(mesh, unit: float = 1e-3, **dims: float) -> dict:
    """Volume (mm^3, mesh and from the parts), bounding box (mm) and the inlet patch."""
    lo, hi = mesh.bounds / unit
    return {
        "volume_mm3": float(mesh.volume / unit**3),
        "parts_volume_mm3": parts_volume_mm3(**dims),
        "bounds_mm": (tuple(float(v) for v in lo), tuple(float(v) for v in hi)),
        "watertight": bool(mesh.is_watertight),
        "faces": int(len(mesh.faces)),
        "inlet": inlet_patch(**dims),
    }


def write_plate_stl(path: str, **dims: float) -> dict:
    """Write the plate cavity (metres) to ``path`` (binary STL); print and return the summary."""
    from pathlib import Path

    mesh = make_plate(**dims)
    p = Path(path)
    if p.parent and not p.parent.exists():
        p.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(str(p), file_type="stl")
    s = summary(mesh, **dims)
    lo, hi = s["bounds_mm"]
    inl = s["inlet"]
    print(f"sphcast plate-stl: wrote {p} ({s['faces']} triangles, watertight: {s['watertight']})")
    print(f"  cavity volume {s['volume_mm3']:.1f} mm^3 (parts {s['parts_volume_mm3']:.1f} mm^3)")
    print("  bounding box [mm]: x {:g}..{:g}  y {:g}..{:g}  z {:g}..{:g}".format(
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
    print("  inlet [m]: centre ({:g}, {:g}, {:g}), size {:g} x {:g}, normal (0, 0, 1)".format(
        *inl["centre"], *inl["size"]))
    return s
