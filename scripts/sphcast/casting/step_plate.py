"""The shipped 3-step plate: a vertical step plate fed from the side, with a riser.

The casting is a vertical plate of three steps, 20, 10 and 6 mm thick, standing side by side
along x, thickest first, all sharing the back plane y = 0 (the thickness is along y, gravity
along -z). It is fed from the side: metal poured into the open top of a sprue beside the
thick step runs down the sprue, along a runner on the floor and through an ingate into the
thick step's left x-face at its bottom; a closed riser (feeder) sits on top of the thick
step. Layout with the defaults (mm; x to the right, y through the thickness, z up; the
side view, not to scale)::

     z
     64 +-----+  <- the pour: the sprue's open top, metal enters along -z
        |     |
        |  S  |
     36 |     |         +-------+
        |     |         |   F   |
     24 |     |       +-+-------+-+----------+----------+
        |     |       |           |          |          |
        |     |       |  step 1   |  step 2  |  step 3  |
      8 |     +-----+-+           |          |          |
        |  S     R   G            |          |          |
      0 +-----+-----+-+-----------+----------+----------+--> x
       -30   -20   -6 0          20         40         60

    part     x            y          z         mm^3
    step 1     0 .. 20    0 .. 20    0 .. 24   9600   (20 mm thick)
    step 2    20 .. 40    0 .. 10    0 .. 24   4800   (10 mm thick)
    step 3    40 .. 60    0 .. 6     0 .. 24   2880   (6 mm thick)
    riser F    2 .. 18    2 .. 18   24 .. 36   3072   (closed on top)
    ingate G  -6 .. 0     6 .. 14    0 .. 6     288
    runner R -20 .. -6    6 .. 14    0 .. 8     896
    sprue S  -30 .. -20   4 .. 14    0 .. 64   6400   (the inlet: its top face z = 64)

* step i (i = 1, 2, 3): ``step{i}_width`` (x) x ``step{i}_thickness`` (y) x ``step_height``
  (z), on the floor z = 0, back face on y = 0; step 1 starts at x = 0, each next step starts
  where the previous one ends;
* the riser, ``riser_width`` (x) x ``riser_depth`` (y) x ``riser_height`` (z), centred on
  step 1's top face and standing on it (open to the step, closed on top);
* the ingate, ``ingate_length`` (x) x ``ingate_width`` (y) x ``ingate_height`` (z), on the
  floor, ending on step 1's left face x = 0, centred on step 1's mid-plane y = T1 / 2;
* the runner, ``runner_length`` (x) x ``runner_width`` (y) x ``runner_height`` (z), on the
  floor, from the sprue's right face to the ingate, centred on the same mid-plane;
* the sprue, ``sprue_width`` (x) x ``sprue_depth`` (y) x ``sprue_height`` (z), on the floor
  left of the runner, its centre ``sprue_y_offset`` from step 1's mid-plane in y; its top
  face is the inlet (metal enters along -z through the whole face).

With the defaults every face lies on a multiple of 2 mm and every part is at least 6 mm in
each direction, so that dx = 2 mm puts at least 3 particles across every section and the
lattice of ``sphcast mould`` (sites half a spacing inside the bounding-box minimum) fills
every part symmetrically.

Arguments are in millimetres, the mesh and the other results in metres. The parts touch
without overlapping, so the cavity volume is their sum (:func:`cavity_volume`). For the
boolean union (trimesh with the manifold3d engine) each part is grown by ``OVERLAP_MM`` into
one neighbour whose face contains the touching face, so that the growth lies inside the
neighbour and the booleans never work on faces that only touch (the approach of
:mod:`sphcast.casting.plate`). The union is made in mm, where every coordinate is an exact small
integer, and then scaled to metres, so the mesh's volume is the sum of the parts to rounding.
See ``inputs/casting/step_plate/README.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plate import Box, named_dimensions    # Box: an axis-aligned box in mm: name, lo, hi

#: Named dimensions in mm.
DEFAULTS: dict[str, float] = {
    "step1_thickness": 20.0,   # y, the thick step (fed by the ingate, carries the riser)
    "step2_thickness": 10.0,   # y, the middle step
    "step3_thickness": 6.0,    # y, the thin step (3 particles across at dx = 2 mm)
    "step1_width": 20.0,       # x, the thick step's face width
    "step2_width": 20.0,       # x, the middle step's face width
    "step3_width": 20.0,       # x, the thin step's face width
    "step_height": 24.0,       # z, all three steps, from the floor z = 0
    "riser_width": 16.0,       # x, centred on step 1's top (2 mm ledge each side)
    "riser_depth": 16.0,       # y, centred on step 1's top (2 mm ledge each side)
    "riser_height": 12.0,      # z, above step 1's top; closed on top
    "ingate_length": 6.0,      # x, from the runner's end to step 1's left face x = 0
    "ingate_width": 8.0,       # y, centred on step 1's mid-plane
    "ingate_height": 6.0,      # z, from the floor: enters step 1 at its bottom
    "runner_length": 14.0,     # x, from the sprue's right face to the ingate
    "runner_width": 8.0,       # y, centred on step 1's mid-plane
    "runner_height": 8.0,      # z, on the floor
    "sprue_width": 10.0,       # x, the inlet's side along x
    "sprue_depth": 10.0,       # y, the inlet's side along y
    "sprue_height": 64.0,      # z, from the floor: top 40 mm above the steps, 28 above the riser
    "sprue_y_offset": -1.0,    # y, sprue centre minus step 1's mid-plane (keeps faces on 2 mm)
}

#: Growth (mm) of a part into its neighbour for the boolean union (stays inside the neighbour).
OVERLAP_MM = 1.0

#: Metres per mm.
UNIT = 1e-3


def _m(mm: float) -> float:
    """mm to m, the float nearest the decimal value (0.009, not 0.009000000000000001)."""
    return float(mm) / 1000.0




def dimensions(**dims: float) -> dict[str, float]:
    """The full set of named dimensions (mm): :data:`DEFAULTS` updated with ``dims``.

    Unknown names, non-positive sizes and parts that would not touch as described raise
    ValueError."""
    d = named_dimensions("step-plate", DEFAULTS, dims, any_sign=("sprue_y_offset",))
    t1, t2, t3 = d["step1_thickness"], d["step2_thickness"], d["step3_thickness"]
    if not t1 >= t2 >= t3:
        raise ValueError("the steps must thin along x: step1_thickness >= step2_thickness "
                         ">= step3_thickness")
    if d["riser_width"] > d["step1_width"] or d["riser_depth"] > t1:
        raise ValueError("the riser must stand on step 1's top face: riser_width <= "
                         "step1_width, riser_depth <= step1_thickness")
    if d["ingate_width"] > t1 or d["ingate_height"] > d["step_height"]:
        raise ValueError("the ingate must end on step 1's face: ingate_width <= "
                         "step1_thickness, ingate_height <= step_height")
    if d["ingate_width"] > d["runner_width"] or d["ingate_height"] > d["runner_height"]:
        raise ValueError("the ingate's section must lie in the runner's: ingate_width <= "
                         "runner_width, ingate_height <= runner_height")
    yc = t1 / 2.0
    ys = yc + d["sprue_y_offset"]
    if (ys - d["sprue_depth"] / 2 > yc - d["runner_width"] / 2
            or ys + d["sprue_depth"] / 2 < yc + d["runner_width"] / 2
            or d["runner_height"] > d["sprue_height"]):
        raise ValueError("the runner's section must lie in the sprue's face (sprue_depth, "
                         "sprue_y_offset, runner_width, runner_height, sprue_height)")
    return d


def parts(**dims: float) -> list[Box]:
    """The seven disjoint parts (mm, touching, not overlapping), in this order: step1, step2,
    step3, riser, ingate, runner, sprue."""
    d = dimensions(**dims)
    H = d["step_height"]
    t1 = d["step1_thickness"]
    x1 = d["step1_width"]
    x2 = x1 + d["step2_width"]
    x3 = x2 + d["step3_width"]
    yc = t1 / 2.0                                   # step 1's mid-plane
    rx0 = (x1 - d["riser_width"]) / 2.0
    ry0 = (t1 - d["riser_depth"]) / 2.0
    gi = d["ingate_width"] / 2.0
    gr = d["runner_width"] / 2.0
    xg = -d["ingate_length"]                        # ingate's left end = runner's right end
    xr = xg - d["runner_length"]                    # runner's left end = sprue's right face
    xs = xr - d["sprue_width"]
    ys = yc + d["sprue_y_offset"]
    hs = d["sprue_depth"] / 2.0
    return [
        Box("step1", (0.0, 0.0, 0.0), (x1, t1, H)),
        Box("step2", (x1, 0.0, 0.0), (x2, d["step2_thickness"], H)),
        Box("step3", (x2, 0.0, 0.0), (x3, d["step3_thickness"], H)),
        Box("riser", (rx0, ry0, H), (rx0 + d["riser_width"], ry0 + d["riser_depth"],
                                     H + d["riser_height"])),
        Box("ingate", (xg, yc - gi, 0.0), (0.0, yc + gi, d["ingate_height"])),
        Box("runner", (xr, yc - gr, 0.0), (xg, yc + gr, d["runner_height"])),
        Box("sprue", (xs, ys - hs, 0.0), (xr, ys + hs, d["sprue_height"])),
    ]


def parts_volume_mm3(**dims: float) -> float:
    """Sum of the parts' volumes (mm^3): the cavity (metal) volume."""
    return float(sum(b.volume for b in parts(**dims)))


def cavity_volume(**dims: float) -> float:
    """The cavity's volume (casting + riser + running system), m^3."""
    return parts_volume_mm3(**dims) * UNIT**3


def casting_volume(**dims: float) -> float:
    """The casting's volume (the three steps; not the riser), m^3."""
    return float(sum(b.volume for b in parts(**dims)[:3])) * UNIT**3


def casting_boxes(**dims: float) -> list[list[float]]:
    """What counts as the casting: the three steps (not the riser), each
    ``[xlo, xhi, ylo, yhi, zlo, zhi]`` in metres (a case file's ``[mould.casting] boxes``)."""
    return [b.metres() for b in parts(**dims)[:3]]


def sprue_top(**dims: float) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """The inlet, the sprue's top face: ``(centre, size)``, the centre (x, y, z) in m and
    the sides along x and y in m. The metal enters along (0, 0, -1)."""
    s = parts(**dims)[6]
    lo, hi = np.asarray(s.lo, float), np.asarray(s.hi, float)     # mm, then to m once
    centre = tuple(_m(v) for v in ((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, hi[2]))
    return centre, (_m(hi[0] - lo[0]), _m(hi[1] - lo[1]))


def _grown(boxes: list[Box]) -> list[Box]:
    """The parts grown by OVERLAP_MM into the neighbour whose face contains the shared face:
    step 2 into step 1, step 3 into step 2, the riser down into step 1, the ingate into
    step 1 and back into the runner, the runner back into the sprue."""
    s1, s2, s3, riser, gate, runner, sprue = boxes

    def ov(nb: Box, axis: int) -> float:
        return min(OVERLAP_MM, float(nb.extents[axis]))

    def grow(b: Box, axis: int, lo: float = 0.0, hi: float = 0.0) -> Box:
        blo, bhi = list(b.lo), list(b.hi)
        blo[axis] -= lo
        bhi[axis] += hi
        return Box(b.name, tuple(blo), tuple(bhi))

    return [
        s1,
        grow(s2, 0, lo=ov(s1, 0)),
        grow(s3, 0, lo=ov(s2, 0)),
        grow(riser, 2, lo=ov(s1, 2)),
        grow(gate, 0, lo=ov(runner, 0), hi=ov(s1, 0)),
        grow(runner, 0, lo=ov(sprue, 0)),
        sprue,
    ]


def make_step_plate(**dims: float):
    """The cavity of the 3-step plate as one watertight :class:`trimesh.Trimesh`, in metres.

    ``dims`` are named dimensions in mm (see :data:`DEFAULTS`). Raises RuntimeError if the
    union is not closed and consistently wound, or its volume differs from the parts' sum
    by more than 1e-9 relative."""
    import trimesh

    boxes = []
    for b in _grown(parts(**dims)):
        m = trimesh.creation.box(extents=b.extents)
        m.apply_translation((np.asarray(b.lo, float) + np.asarray(b.hi, float)) / 2.0)
        boxes.append(m)
    mesh = trimesh.boolean.union(boxes, engine="manifold")
    mesh.merge_vertices()
    mesh.apply_scale(UNIT)
    want = cavity_volume(**dims)
    if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
        raise RuntimeError("step-plate union is not a closed, consistently oriented mesh")
    if abs(mesh.volume - want) > 1e-9 * want:
        raise RuntimeError(f"step-plate union volume {mesh.volume:.12g} m^3 differs from the "
                           f"parts' sum {want:.12g} m^3")
    return mesh


def write_stl(path: str | Path, **dims: float) -> dict:
    """Write the cavity (metres, binary STL) to ``path``; print and return a summary:
    ``faces``, ``watertight``, ``volume`` and ``casting_volume`` (m^3), ``bounds`` (m),
    ``inlet`` (centre, size)."""
    mesh = make_step_plate(**dims)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    mesh.export(str(p), file_type="stl")
    centre, size = sprue_top(**dims)
    s = {
        "faces": int(len(mesh.faces)),
        "watertight": bool(mesh.is_watertight),
        "volume": float(mesh.volume),
        "parts_volume": cavity_volume(**dims),
        "casting_volume": casting_volume(**dims),
        "bounds": [[float(v) for v in row] for row in mesh.bounds],
        "inlet": {"centre": centre, "size": size},
    }
    lo, hi = np.asarray(s["bounds"]) / UNIT
    print(f"step plate: wrote {p} ({s['faces']} triangles, watertight: {s['watertight']})")
    print(f"  cavity volume {s['volume'] / UNIT**3:.1f} mm^3 (parts "
          f"{s['parts_volume'] / UNIT**3:.1f}), casting {s['casting_volume'] / UNIT**3:.1f} mm^3")
    print("  bounding box [mm]: x {:g}..{:g}  y {:g}..{:g}  z {:g}..{:g}".format(
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
    print("  inlet [m]: centre ({:g}, {:g}, {:g}), size {:g} x {:g}, metal enters along "
          "(0, 0, -1)".format(*centre, *size))
    return s
