"""``sphcast mould``: a LAMMPS data file of dummy wall particles (and fluid) from a cavity mesh.

The input is any closed (watertight) triangle mesh of the mould cavity, in the deck's length
unit (metres for the SI decks). The output is a LAMMPS data file for ``atom_style sph``:

* type 2: dummy wall particles, the sites of a cubic lattice of spacing ``dx`` OUTSIDE the
  cavity (or on its surface) that lie within ``layers`` lattice steps of the cavity's
  interior sites or within ``layers*dx`` of its surface; each carries a unit normal pointing
  INTO the cavity: ``n = (c - x)/|c - x|`` with ``c`` the closest point of the surface
  (minus the face normal there for a site on the surface);
* type 1 (optional): fluid particles at the lattice sites inside the cavity that lie in the
  ``--fluid`` box; their normal is 0 0 0;
* a ``Normals`` section for every atom, read by
  ``fix nrm all property/atom d2_normal 3`` + ``read_data FILE fix nrm NULL Normals``.

The lattice sites are at ``origin + (i + 0.5)*dx`` per axis, the origin being the mesh's
bounding-box minimum (``align min``, default) or shifted by half the leftover
``extent - floor(extent/dx)*dx`` (``align centre``). A cavity whose faces lie at whole
multiples of dx from the bounding-box minimum then has its sites half a spacing inside
every face, placed symmetrically.

Containment (ray tests) and closest points are trimesh's; the mesh is first mapped to
lattice units (origin at 0, dx = 1), so trimesh's absolute tolerances (1e-8) act on
numbers of order one whatever the length unit.

See ``docs/mould.md``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Largest lattice (number of sites in the grid) the tool builds.
MAX_SITES = 10_000_000
#: A site this close to the surface (in units of dx) counts as on the surface.
ON_SURFACE = 1e-6
#: Default density (kg/m^3): the paper's aluminium (the paper's section 2; docs/model.md).
RHO0_DEFAULT = 2371.0
#: Default box margin beyond the outermost particle, in units of dx.
MARGIN_DEFAULT = 3.0
#: The lattice origin is rounded to a multiple of SNAP*dx.
SNAP = 1e-3
#: Points per closest-point query chunk (bounds trimesh's memory use).
_CHUNK = 4_000


class MouldError(Exception):
    """A mesh or argument problem; ``str()`` is the one-line reason."""


@dataclass
class Mould:
    """The particles of a mould (positions in the mesh's unit)."""

    dx: float
    layers: int
    x: np.ndarray                 # (n, 3) positions
    type: np.ndarray              # (n,) 1 fluid, 2 wall
    normal: np.ndarray            # (n, 3) unit normals into the cavity (fluid: 0)
    cavity_volume: float          # mesh volume
    n_capacity: int               # interior lattice sites (fluid capacity)
    n_on_surface: int = 0         # sites exactly on the surface (made wall particles)
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inverted: bool = False        # the mesh was inside-out and was flipped
    boxes: list = field(default_factory=list)   # cavity cells merged into (lo, hi) boxes
    n_opened: int = 0             # wall sites removed by --open boxes
    interior_ijk: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), int))
    #                               lattice indices of the interior sites (fluid capacity):
    #                               site (i, j, k) at origin + ((i, j, k) + 0.5) dx

    @property
    def interior(self) -> np.ndarray:
        """Positions of the interior lattice sites (the fluid capacity)."""
        return self.origin + (self.interior_ijk + 0.5) * self.dx

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.type == 2))

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.type == 1))

    def bounds(self, kind: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        x = self.x if kind is None else self.x[self.type == kind]
        if len(x) == 0:
            return np.zeros(3), np.zeros(3)
        return x.min(axis=0), x.max(axis=0)


def _one_line(s: str) -> str:
    return " ".join(str(s).split()) or "unknown error"


def load_cavity(path: str | Path):
    """Read a closed triangle mesh; raise MouldError with a one-line reason otherwise."""
    import trimesh

    p = Path(path)
    if not p.exists():
        raise MouldError("no such file")
    if not p.is_file():
        raise MouldError("not a regular file")
    try:
        mesh = trimesh.load(str(p), force="mesh")
    except ImportError:
        # trimesh falls back to guessing a text encoding (an optional module) for content
        # that is neither binary nor ASCII STL
        raise MouldError("cannot read mesh (not a valid mesh file)") from None
    except Exception as e:  # trimesh raises many kinds for unreadable input
        raise MouldError(f"cannot read mesh ({_one_line(e)})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(getattr(mesh, "faces", [])) == 0:
        raise MouldError("cannot read mesh (no triangles found)")
    if not np.all(np.isfinite(mesh.vertices)):
        raise MouldError("mesh has non-finite vertex coordinates")
    mesh.remove_unreferenced_vertices()
    check_closed(mesh)
    return mesh


def check_closed(mesh) -> None:
    """MouldError unless the mesh is watertight, consistently wound and of non-zero volume."""
    import trimesh

    if not mesh.is_watertight:
        edges = mesh.edges_sorted
        n_open = len(trimesh.grouping.group_rows(edges, require_count=1))
        if n_open:
            raise MouldError(f"mesh is not watertight ({n_open} open edges)")
        _, counts = np.unique(edges, axis=0, return_counts=True)
        n_multi = int(np.count_nonzero(counts > 2))
        raise MouldError(f"mesh is not watertight ({n_multi} edges shared by more than "
                         "two triangles)")
    if not mesh.is_winding_consistent:
        raise MouldError("mesh has inconsistent triangle winding")
    if not abs(mesh.volume) > 0.0:
        raise MouldError("mesh encloses no volume")


def _lattice_axes(lo: np.ndarray, hi: np.ndarray, dx: float, layers: int, align: str):
    """Origin and per-axis index ranges: sites at origin + (i + 0.5)*dx."""
    ext = hi - lo
    if align == "min":
        origin = lo.copy()
    elif align in ("centre", "center"):
        origin = lo + (ext - np.floor(ext / dx + 1e-9) * dx) / 2.0
    else:
        raise MouldError(f"unknown alignment {align!r} (min or centre)")
    # snap to 1e-3 dx: an STL stores float32 vertices, whose rounding (about 1e-7 of the
    # coordinates) would otherwise show in every position (0.000999999905 for 0.001)
    q = dx * SNAP
    origin = np.round(origin / q) * q
    pad = layers + 1
    n_in = np.ceil((hi - origin) / dx - 1e-9).astype(int)
    axes = [np.arange(-pad, n_in[k] + pad) for k in range(3)]
    return origin, axes


def merge_boxes(cells: np.ndarray) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """Cover the True cells of a 3D bool array by disjoint boxes (greedy: grow along i, then
    j, then k). Returns [(lo, hi)] with hi exclusive, in cell indices."""
    free = cells.copy()
    out = []
    ni, nj, nk = free.shape
    for i, j, k in zip(*np.nonzero(free)):
        if not free[i, j, k]:
            continue
        i1 = i + 1
        while i1 < ni and free[i1, j, k]:
            i1 += 1
        j1 = j + 1
        while j1 < nj and free[i:i1, j1, k].all():
            j1 += 1
        k1 = k + 1
        while k1 < nk and free[i:i1, j:j1, k1].all():
            k1 += 1
        free[i:i1, j:j1, k:k1] = False
        out.append(((int(i), int(j), int(k)), (int(i1), int(j1), int(k1))))
    return out


def build_mould(mesh, dx: float, layers: int = 3,
                fluid_box: tuple[float, float, float, float, float, float] | None = None,
                align: str = "min", open_boxes=(), open_masks=()) -> Mould:
    """Wall (and fluid) particles on the dx lattice for the closed cavity ``mesh``.
    ``open_boxes`` (xlo xhi ylo yhi zlo zhi) and ``open_masks`` (callables taking the site
    positions (n, 3) and returning a bool mask) remove wall sites: an opening such as an
    inlet."""
    import trimesh
    from scipy import ndimage

    if not (dx > 0.0 and math.isfinite(dx)):
        raise MouldError(f"--dx must be positive (got {dx!r})")
    if int(layers) != layers or layers < 1:
        raise MouldError(f"--layers must be a positive integer (got {layers!r})")
    layers = int(layers)
    check_closed(mesh)
    mesh = mesh.copy()
    inverted = False
    if mesh.volume < 0.0:
        mesh.invert()
        inverted = True
    lo, hi = mesh.bounds
    origin, axes = _lattice_axes(lo, hi, dx, layers, align)
    shape = tuple(len(a) for a in axes)
    nsites = int(np.prod(shape))
    if nsites > MAX_SITES:
        raise MouldError(f"lattice too large ({nsites} sites > {MAX_SITES}): increase --dx")
    if min(int(np.ceil((hi[k] - lo[k]) / dx)) for k in range(3)) < 1:
        raise MouldError("mesh is flat")

    # lattice units: origin at 0, spacing 1; site (i, j, k) at (i + 0.5, j + 0.5, k + 0.5)
    m = mesh.copy()
    m.apply_translation(-origin)
    m.apply_scale(1.0 / dx)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    pts = grid + 0.5

    inside = np.zeros(len(pts), dtype=bool)
    for s in range(0, len(pts), _CHUNK):
        inside[s:s + _CHUNK] = m.contains(pts[s:s + _CHUNK])

    # closest points: all sites not inside, and the inside sites next to a non-inside site
    # (the only ones that can lie on the surface)
    inside3 = inside.reshape(shape)
    boundary3 = inside3 & ~ndimage.minimum_filter(inside3, size=3, mode="constant", cval=0)
    query = np.flatnonzero(~inside | boundary3.ravel())
    close = np.zeros((len(query), 3))
    dist = np.zeros(len(query))
    tri = np.zeros(len(query), dtype=np.int64)
    for s in range(0, len(query), _CHUNK):
        q = query[s:s + _CHUNK]
        c, d, t = trimesh.proximity.closest_point(m, pts[q])
        close[s:s + len(q)], dist[s:s + len(q)], tri[s:s + len(q)] = c, d, t
    distance = np.full(len(pts), np.inf)
    distance[query] = dist
    on_surface = distance <= ON_SURFACE

    fluid_ok = inside & ~on_surface                     # interior sites: fluid capacity
    near = ndimage.maximum_filter(fluid_ok.reshape(shape), size=2 * layers + 1,
                                  mode="constant", cval=0).ravel()
    wall = ~fluid_ok & (near | (distance <= layers * (1.0 + 1e-9)))

    xs = origin + pts * dx
    n_opened = 0
    for ob in open_boxes or ():
        b = np.asarray(ob, float).reshape(3, 2)
        if np.any(b[:, 1] < b[:, 0]):
            raise MouldError("--open needs xlo <= xhi, ylo <= yhi, zlo <= zhi")
        inbox = np.all((xs >= b[:, 0]) & (xs <= b[:, 1]), axis=1)
        n_opened += int(np.count_nonzero(wall & inbox))
        wall &= ~inbox
    for mask in open_masks or ():
        inbox = np.asarray(mask(xs), bool)
        n_opened += int(np.count_nonzero(wall & inbox))
        wall &= ~inbox

    # normals into the cavity, in the query arrays' order
    qpos = np.full(len(pts), -1, dtype=np.int64)
    qpos[query] = np.arange(len(query))
    widx = np.flatnonzero(wall)
    wq = qpos[widx]
    if np.any(wq < 0):  # cannot happen: wall sites are never strictly inside
        raise MouldError("internal error: wall site without a closest point")
    vec = close[wq] - pts[widx]
    d = dist[wq]
    nrm = np.empty_like(vec)
    off = d > ON_SURFACE
    nrm[off] = vec[off] / d[off, None]
    nrm[~off] = -m.face_normals[tri[wq[~off]]]
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    # round-off of the closest points (~1e-16) would leave a face's normal at (1, 3e-17, 0)
    nrm[np.abs(nrm) < 1e-12] = 0.0
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]

    if fluid_box is not None:
        b = np.asarray(fluid_box, float).reshape(3, 2)
        if np.any(b[:, 1] < b[:, 0]):
            raise MouldError("--fluid needs xlo <= xhi, ylo <= yhi, zlo <= zhi")
        inbox = np.all((xs >= b[:, 0]) & (xs <= b[:, 1]), axis=1)
        fidx = np.flatnonzero(fluid_ok & inbox)
    else:
        fidx = np.zeros(0, dtype=np.int64)

    # the cavity as boxes of whole cells [a, a+1]*dx around the interior sites
    a0 = np.array([ax[0] for ax in axes], float)
    boxes = [(origin + (a0 + np.array(lo)) * dx, origin + (a0 + np.array(hi)) * dx)
             for lo, hi in merge_boxes(fluid_ok.reshape(shape))]
    x = np.concatenate([xs[fidx], xs[widx]])
    typ = np.concatenate([np.ones(len(fidx), int), np.full(len(widx), 2)])
    normal = np.concatenate([np.zeros((len(fidx), 3)), nrm])
    return Mould(dx=float(dx), layers=layers, x=x, type=typ, normal=normal,
                 cavity_volume=float(mesh.volume), n_capacity=int(fluid_ok.sum()),
                 n_on_surface=int(np.count_nonzero(on_surface & wall)), origin=origin,
                 inverted=inverted, boxes=boxes, n_opened=n_opened,
                 interior_ijk=grid[fluid_ok].astype(np.int64))


#: The cavity region reaches this many dx beyond the cells: up to the first wall layer.
REGION_PAD_DEFAULT = 0.5


def write_region(path: str | Path, mould: Mould, name: str = "cavity",
                 pad: float = REGION_PAD_DEFAULT) -> None:
    """A LAMMPS include file defining region NAME as the union of the cavity's cell boxes
    (the lattice cells of the fluid capacity sites, merged; the cavity itself for a mesh
    whose faces lie on cell faces), each box grown by ``pad*dx`` on every side. With the
    default pad of 1/2 the region reaches the centres of the first wall layer: a fluid
    particle outside it has passed a wall particle."""
    if not (pad >= 0.0 and math.isfinite(pad)):
        raise MouldError(f"--region-pad must not be negative (got {pad!r})")
    if not mould.boxes:
        raise MouldError("no interior lattice sites: the cavity region would be empty")
    write_box_region(path, mould.boxes, mould.dx, name, pad,
                     f"# sphcast mould: cavity as {len(mould.boxes)} boxes of dx = "
                     f"{mould.dx:.9g} cells\n# ({mould.n_capacity} cells, volume "
                     f"{mould.n_capacity * mould.dx**3:.9g}), each grown by {pad:g} dx")


def write_box_region(path: str | Path, boxes, dx: float, name: str, pad: float,
                     comment: str) -> None:
    """A LAMMPS include file defining region NAME as the union of ``boxes`` ((lo, hi)
    pairs), each grown by ``pad*dx``."""
    lines = comment.splitlines()
    names = []
    g = pad * dx
    boxes = [(np.asarray(lo) - g, np.asarray(hi) + g) for lo, hi in boxes]
    for k, (lo, hi) in enumerate(boxes):
        nm = f"{name}_{k + 1}"
        names.append(nm)
        lines.append(f"region {nm} block {lo[0]:.10g} {hi[0]:.10g} {lo[1]:.10g} {hi[1]:.10g} "
                     f"{lo[2]:.10g} {hi[2]:.10g} units box")
    if len(names) == 1:
        lines.append(f"region {name} block " + " ".join(
            f"{boxes[0][0][k]:.10g} {boxes[0][1][k]:.10g}" for k in range(3))
            + " units box")
    else:
        lines.append(f"region {name} union {len(names)} " + " ".join(names))
    Path(path).write_text("\n".join(lines) + "\n")


def write_data(path: str | Path, mould: Mould, rho0: float = RHO0_DEFAULT,
               margin: float = MARGIN_DEFAULT, source: str = "") -> None:
    """Write the LAMMPS data file (atom_style sph, Normals section for every atom)."""
    if not (rho0 > 0.0 and math.isfinite(rho0)):
        raise MouldError(f"--rho0 must be positive (got {rho0!r})")
    if len(mould.x) == 0:
        raise MouldError("no particles (mesh smaller than the lattice spacing?)")
    dx = mould.dx
    lo, hi = mould.bounds()
    blo, bhi = lo - margin * dx, hi + margin * dx
    mass = rho0 * dx**3
    n = len(mould.x)
    lines = [
        f"LAMMPS data file: sphcast mould of {source or 'a cavity mesh'} "
        f"(dx {dx:.9g}, {mould.layers} layers)",
        f"# sphcast mould: {mould.n_wall} wall (type 2), {mould.n_fluid} fluid (type 1); "
        f"fluid capacity {mould.n_capacity} sites; cavity volume {mould.cavity_volume:.9g}",
        "# read with: fix nrm all property/atom d2_normal 3 ; "
        "read_data FILE fix nrm NULL Normals",
        "",
        f"{n} atoms",
        "2 atom types",
        "",
        f"{blo[0]:.10g} {bhi[0]:.10g} xlo xhi",
        f"{blo[1]:.10g} {bhi[1]:.10g} ylo yhi",
        f"{blo[2]:.10g} {bhi[2]:.10g} zlo zhi",
        "",
        "Masses",
        "",
        f"1 {mass:.10g}",
        f"2 {mass:.10g}",
        "",
        "Atoms # sph",
        "",
    ]
    ids = np.arange(1, n + 1)
    rho = f"{rho0:.10g}"
    atoms = [f"{i} {t} {rho} 0 1 {p[0]:.10g} {p[1]:.10g} {p[2]:.10g}"
             for i, t, p in zip(ids, mould.type, mould.x)]
    nrm = [f"{i} {v[0]:.12g} {v[1]:.12g} {v[2]:.12g}" for i, v in zip(ids, mould.normal)]
    text = "\n".join(lines + atoms + ["", "Normals", ""] + nrm) + "\n"
    Path(path).write_text(text)


def summary_lines(mould: Mould, out: str) -> list[str]:
    wlo, whi = mould.bounds(2)
    dx3 = mould.dx**3
    s = [
        f"sphcast mould: wrote {out}",
        f"  particles: {mould.n_wall} wall (type 2), {mould.n_fluid} fluid (type 1), "
        f"{len(mould.x)} total",
        "  wall bounding box: x {:.6g}..{:.6g}  y {:.6g}..{:.6g}  z {:.6g}..{:.6g}".format(
            wlo[0], whi[0], wlo[1], whi[1], wlo[2], whi[2]),
        f"  cavity volume {mould.cavity_volume:.6g}; fluid capacity {mould.n_capacity} sites "
        f"({mould.n_capacity * dx3:.6g}); fluid volume {mould.n_fluid * dx3:.6g}",
    ]
    if mould.n_on_surface:
        s.append(f"  {mould.n_on_surface} sites on the surface made wall particles")
    if mould.n_opened:
        s.append(f"  {mould.n_opened} wall sites removed by --open")
    if mould.inverted:
        s.append("  note: the mesh was inside-out; it was flipped")
    return s


def make_mould(cavity: str, out: str, dx: float, layers: int = 3,
               fluid: list[float] | None = None, rho0: float = RHO0_DEFAULT,
               align: str = "min", margin: float = MARGIN_DEFAULT,
               quiet: bool = False, open_boxes=(), region: str | None = None,
               region_pad: float = REGION_PAD_DEFAULT) -> Mould:
    """Read ``cavity``, build the mould and write ``out``; MouldError on any problem."""
    if not (dx > 0.0 and math.isfinite(dx)):
        raise MouldError(f"--dx must be positive (got {dx!r})")
    if int(layers) != layers or layers < 1:
        raise MouldError(f"--layers must be a positive integer (got {layers!r})")
    if not (rho0 > 0.0 and math.isfinite(rho0)):
        raise MouldError(f"--rho0 must be positive (got {rho0!r})")
    mesh = load_cavity(cavity)
    mould = build_mould(mesh, dx, layers, None if fluid is None else tuple(fluid), align,
                        open_boxes=open_boxes)
    write_data(out, mould, rho0=rho0, margin=margin, source=Path(cavity).name)
    if region:
        write_region(region, mould, pad=region_pad)
    if not quiet:
        print("\n".join(summary_lines(mould, out)))
        if region:
            print(f"  cavity region: {region} ({len(mould.boxes)} boxes)")
    return mould


def main(args) -> int:
    """The ``sphcast mould`` subcommand (``args`` from argparse)."""
    try:
        if args.margin < 0:
            raise MouldError("--margin must not be negative")
        make_mould(args.cavity, args.output, args.dx, args.layers, args.fluid, args.rho0,
                   args.align, args.margin, open_boxes=args.open or (), region=args.region,
                   region_pad=args.region_pad)
    except MouldError as e:
        print(f"sphcast mould: error: {args.cavity}: {_one_line(e)}", file=sys.stderr)
        return 1
    except OSError as e:  # writing the output
        print(f"sphcast mould: error: {args.output}: {_one_line(e.strerror or e)}",
              file=sys.stderr)
        return 1
    return 0


def add_parser(sub) -> None:
    """Register ``mould`` on an argparse subparsers object."""
    p = sub.add_parser("mould", help="dummy wall particles (and fluid) from a cavity mesh",
                       description="Turn a closed triangle mesh of the mould cavity into a "
                       "LAMMPS data file (atom_style sph) of dummy wall particles (type 2) "
                       "with inward normals, and optionally fluid particles (type 1).")
    p.add_argument("cavity", help="closed (watertight) triangle mesh of the cavity (STL, ...)")
    p.add_argument("--dx", type=float, required=True, help="lattice spacing (mesh units)")
    p.add_argument("--layers", type=int, default=3, help="wall layers (3 or 4; default 3)")
    p.add_argument("-o", "--output", required=True, help="data file to write")
    p.add_argument("--fluid", type=float, nargs=6, metavar=("XLO", "XHI", "YLO", "YHI",
                   "ZLO", "ZHI"), help="fill the interior sites in this box with fluid")
    p.add_argument("--open", type=float, nargs=6, action="append", metavar=("XLO", "XHI",
                   "YLO", "YHI", "ZLO", "ZHI"),
                   help="remove the wall particles in this box (an opening, e.g. the inlet); "
                   "repeatable")
    p.add_argument("--region", metavar="FILE",
                   help="also write a LAMMPS include file defining region 'cavity'")
    p.add_argument("--region-pad", type=float, default=REGION_PAD_DEFAULT, metavar="P",
                   help="grow the region's boxes by P*dx (default 0.5: to the first wall layer)")
    p.add_argument("--rho0", type=float, default=RHO0_DEFAULT,
                   help=f"density of every particle (default {RHO0_DEFAULT:g})")
    p.add_argument("--align", choices=["min", "centre"], default="min",
                   help="lattice origin: bounding-box minimum (default) or centred leftover")
    p.add_argument("--margin", type=float, default=MARGIN_DEFAULT,
                   help=f"box margin beyond the particles, in dx (default {MARGIN_DEFAULT:g})")
