"""The case file of ``sphcast fill CASE.toml``: its keys, units, defaults and checks.

Units: positions and sizes of the geometry (``[pour] centre``, ``size``, ``diameter``,
``[mould] transform.translate``, ``[mould.casting]`` boxes, ``[pour] head``) are in the
mould's ``units`` (``mm`` or ``m``, the STL's unit); ``[run] dx`` is in metres; every other
number is SI (kg/m^3, Pa s, m^3/s, m/s, s, degrees C, W/m/K, J/kg/K, W/m^2/K).

Every mistake is a :class:`CaseError` whose text names the key (``[pour] flow``) and the
offending value. See docs/casting.md for every key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib


class CaseError(Exception):
    """A mistake in the case file: one line naming the key and the value."""


#: Metal presets. Sources: A356 liquid at about 700 C (density, viscosity: the values of
#: Song et al. 2019 for their aluminium, 2371 kg/m^3 and 1.6 mPa s; thermal values: ASM
#: Handbook vol. 15 (2008) and Campbell, Castings (2003): liquidus 615 C, solidus 555 C,
#: latent heat 389 kJ/kg, cp 1100 J/kg/K, k 90 W/m/K); water at 20 C (NIST: 998.2 kg/m^3,
#: 1.002 mPa s). vcrit: Campbell's critical meniscus speed (Runyoro, Boutorabi & Campbell,
#: AFS Trans. 100 (1992) 225), 0.5 m/s for aluminium; for water the same criterion
#: 2 (sigma g / rho)^(1/4) with sigma = 0.072 N/m gives 0.33 m/s.
PRESETS: dict[str, dict] = {
    "A356": {"density": 2371.0, "viscosity": 1.6e-3, "vcrit": 0.5,
             "liquidus": 615.0, "solidus": 555.0, "latent_heat": 3.89e5,
             "specific_heat": 1100.0, "conductivity": 90.0, "pour_temperature": 700.0},
    "water": {"density": 998.2, "viscosity": 1.002e-3, "vcrit": 0.33},
}

#: The numerics presets (fix sphcast/integrate and fix sphcast/wall settings). "default"
#: is the casting deck's validated setup (docs/casting.md); "robust" is the stability
#: suite's surviving setup for violent filling (docs/stability.md): the complete reinit and
#: the guard's corner rule, with the sound speed raised 2.5 x.
NUMERICS: dict[str, dict] = {
    "default": {"reinit": "reinit 0.02 reinit/floor 0.99 reinit/every 5 reinit/surface yes",
                "guard": "guard yes", "c0_factor": 1.0, "kernel": "cubic",
                "diffusion": "molteni 0.1", "cfl": 0.25, "model": "adami"},
    "robust": {"reinit": "reinit 0.4 reinit/target complete", "guard": "guard yes guard/corners yes",
               "c0_factor": 2.5, "kernel": "cubic", "diffusion": "molteni 0.1", "cfl": 0.25,
               "model": "adami"},
}

G = 9.81
UNITS = {"mm": 1e-3, "m": 1.0}

SCHEMA = {
    "mould": {"stl", "units", "transform", "casting", "gravity", "layers"},
    "metal": {"preset", "density", "viscosity", "vcrit", "liquidus", "solidus", "latent_heat",
              "specific_heat", "conductivity", "pour_temperature"},
    "pour": {"centre", "normal", "shape", "size", "diameter", "radius", "flow", "velocity",
             "head", "table", "volume", "time", "buffer"},
    "run": {"dx", "end", "full", "time", "after", "np", "numerics", "c0", "dump", "thermo",
            "restart"},
    "thermal": {"enabled", "mould_temperature", "htc", "stop", "cold_shut_margin"},
    "probes": {"points", "names"},
}


@dataclass
class Casting:
    """What counts as the casting: boxes (m, each [xlo, xhi, ylo, yhi, zlo, zhi]) or a
    second STL; neither: the whole cavity."""
    boxes: list = field(default_factory=list)
    stl: Path | None = None

    @property
    def whole_cavity(self) -> bool:
        return not self.boxes and self.stl is None


@dataclass
class Case:
    path: Path                    # the case file
    stl: Path
    units: str
    scale: float                  # metres per mould unit
    rotate: tuple                 # degrees about x, y, z
    translate: tuple              # metres
    casting: Casting
    gravity: tuple                # unit vector
    layers: int
    metal: dict                   # density, viscosity, vcrit (+ thermal values)
    metal_name: str
    centre: tuple                 # m
    normal: tuple                 # unit vector, into the cavity
    shape: str                    # rectangle | disc
    size: tuple                   # m: (s1, s2) or (diameter,)
    rate_kind: str                # flow | velocity | head | table
    rate: float                   # m^3/s (flow, head) or m/s (velocity); table: 0
    head: float | None            # m, the basin's level above the casting's bottom
    table: list | None            # [(t, Q)]
    stop_volume: float | None     # m^3 (None with stop_time or: the cavity's volume)
    stop_time: float | None
    buffer: int
    dx: float
    end_full: float | None
    end_time: float | None
    after: float
    np: int
    numerics: str
    c0: float | None              # None: from the pour and the drop height
    dump: float
    thermo: int
    restart: int
    thermal: dict | None
    probes: list = field(default_factory=list)    # [(name, (x, y, z) m)]: pressure gauges

    def numerics_settings(self) -> dict:
        return NUMERICS[self.numerics]


def _err(key: str, msg: str) -> CaseError:
    return CaseError(f"{key}: {msg}")


def _num(d: dict, sect: str, key: str, default=None, positive=True, allow_zero=False):
    v = d.get(key, default)
    name = f"[{sect}] {key}"
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(name, f"{v!r} must be a number")
    v = float(v)
    if not math.isfinite(v):
        raise _err(name, f"{v!r} must be finite")
    if positive and not (v > 0 or (allow_zero and v == 0)):
        raise _err(name, f"{v!r} must be {'non-negative' if allow_zero else 'positive'}")
    return v


def _vec(d: dict, sect: str, key: str, n: int, default=None, unit: bool = False):
    v = d.get(key, default)
    name = f"[{sect}] {key}"
    if v is None:
        return None
    if (not isinstance(v, list) or len(v) != n
            or any(isinstance(a, bool) or not isinstance(a, (int, float)) for a in v)):
        raise _err(name, f"{v!r} must be a list of {n} numbers")
    v = [float(a) for a in v]
    if not all(math.isfinite(a) for a in v):
        raise _err(name, f"{v!r} must be finite")
    if unit:
        L = math.sqrt(sum(a * a for a in v))
        if L == 0:
            raise _err(name, f"{v!r} must not be zero")
        v = [a / L for a in v]
    return tuple(v)


def _int(d: dict, sect: str, key: str, default: int, lo: int, hi: int) -> int:
    v = d.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise _err(f"[{sect}] {key}", f"{v!r} must be an integer from {lo} to {hi}")
    return v


def _file(base: Path, v, key: str) -> Path:
    if not isinstance(v, str) or not v:
        raise _err(key, f"{v!r} must be a file name")
    p = Path(v)
    p = p if p.is_absolute() else (base / p)
    if not p.is_file():
        raise _err(key, f"{v!r}: no such file (looked for {p})")
    return p.resolve()


def read_table(path: Path, key: str) -> list:
    """A pour table: rows ``t Q`` (s, m^3/s), commas or spaces, ``#`` comments."""
    rows = []
    for k, line in enumerate(path.read_text().splitlines(), 1):
        line = line.split("#", 1)[0].replace(",", " ").strip()
        if not line:
            continue
        try:
            t, q = (float(a) for a in line.split()[:2])
        except ValueError:
            if not rows and not any(c.isdigit() for c in line.split()[0]):
                continue          # a header line
            raise _err(key, f"{path.name} line {k}: {line!r} is not two numbers t Q") from None
        rows.append((t, q))
    if len(rows) < 2:
        raise _err(key, f"{path.name}: needs at least two rows t Q")
    if len(rows) > 200:
        raise _err(key, f"{path.name}: {len(rows)} rows; at most 200")
    ts = [r[0] for r in rows]
    if ts[0] != 0.0 or any(b <= a for a, b in zip(ts, ts[1:])):
        raise _err(key, f"{path.name}: the times must start at 0 and increase")
    if any(q < 0 or not math.isfinite(q) for _, q in rows):
        raise _err(key, f"{path.name}: a rate is negative or not finite")
    return rows


def load_case(path: str | Path) -> Case:
    """Read and check a case file (or a folder holding ``case.toml``)."""
    p = Path(path)
    if p.is_dir():
        p = p / "case.toml"
    if not p.is_file():
        raise CaseError(f"{path}: no such case file")
    try:
        doc = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise CaseError(f"{p.name}: not valid TOML ({e})") from None
    return parse_case(doc, p.resolve())


def parse_case(doc: dict, path: Path) -> Case:
    base = path.parent
    for sect in doc:
        if sect not in SCHEMA:
            raise CaseError(f"[{sect}]: unknown section (expected one of "
                            f"{', '.join(SCHEMA)})")
        if not isinstance(doc[sect], dict):
            raise CaseError(f"{sect}: must be a table [{sect}]")
        for k in doc[sect]:
            if k not in SCHEMA[sect]:
                raise CaseError(f"[{sect}] {k}: unknown key (expected one of "
                                f"{', '.join(sorted(SCHEMA[sect]))})")
    for sect in ("mould", "pour", "run"):
        if sect not in doc:
            raise CaseError(f"[{sect}]: missing section")
    m, po, r = doc["mould"], doc["pour"], doc["run"]

    # [mould]
    if "stl" not in m:
        raise CaseError("[mould] stl: missing (the cavity's STL file)")
    stl = _file(base, m["stl"], "[mould] stl")
    units = m.get("units")
    if units not in UNITS:
        raise CaseError(f"[mould] units: {units!r} must be \"mm\" or \"m\" (the STL's unit)")
    scale = UNITS[units]
    tr = m.get("transform", {})
    if not isinstance(tr, dict):
        raise CaseError(f"[mould] transform: {tr!r} must be a table {{rotate = [..], "
                        "translate = [..]}}")
    for k in tr:
        if k not in ("rotate", "translate"):
            raise CaseError(f"[mould] transform.{k}: unknown key (rotate, translate)")
    rotate = _vec({"transform.rotate": tr.get("rotate", [0, 0, 0])}, "mould",
                  "transform.rotate", 3)
    translate = tuple(a * scale for a in _vec(
        {"transform.translate": tr.get("translate", [0, 0, 0])}, "mould",
        "transform.translate", 3))
    gravity = _vec(m, "mould", "gravity", 3, [0, 0, -1], unit=True)
    layers = _int(m, "mould", "layers", 3, 2, 6)
    casting = Casting()
    c = m.get("casting")
    if c is not None:
        if not isinstance(c, dict) or len(c) != 1 or next(iter(c)) not in ("box", "boxes", "stl"):
            raise CaseError(f"[mould.casting]: {c!r} must hold one of box, boxes, stl")
        if "stl" in c:
            casting.stl = _file(base, c["stl"], "[mould.casting] stl")
        else:
            bx = [c["box"]] if "box" in c else c["boxes"]
            if not isinstance(bx, list) or not bx:
                raise CaseError(f"[mould.casting] boxes: {bx!r} must be a list of boxes")
            for b in bx:
                v = _vec({"box": b}, "mould.casting", "box", 6)
                if not (v[0] < v[1] and v[2] < v[3] and v[4] < v[5]):
                    raise CaseError(f"[mould.casting] box: {list(b)!r} needs xlo < xhi, "
                                    "ylo < yhi, zlo < zhi")
                casting.boxes.append([a * scale for a in v])

    # [metal]
    me = doc.get("metal", {})
    preset = me.get("preset", "A356")
    if preset not in PRESETS and preset != "none":
        raise CaseError(f"[metal] preset: {preset!r} unknown (one of "
                        f"{', '.join(PRESETS)}, or \"none\" with density and viscosity)")
    metal = dict(PRESETS.get(preset, {}))
    for k in SCHEMA["metal"] - {"preset"}:
        v = _num(me, "metal", k, positive=k not in ("liquidus", "solidus", "pour_temperature"))
        if v is not None:
            metal[k] = v
    for k in ("density", "viscosity"):
        if k not in metal:
            raise CaseError(f"[metal] {k}: missing (preset \"none\" needs density and viscosity)")
    metal.setdefault("vcrit", 0.5)

    # [pour]
    for k in ("centre", "normal"):
        if k not in po:
            raise CaseError(f"[pour] {k}: missing")
    centre = tuple(a * scale for a in _vec(po, "pour", "centre", 3))
    normal = _vec(po, "pour", "normal", 3, unit=True)
    shape = po.get("shape", "rectangle")
    if shape not in ("rectangle", "disc"):
        raise CaseError(f"[pour] shape: {shape!r} must be \"rectangle\" or \"disc\"")
    if shape == "rectangle":
        if "size" not in po:
            raise CaseError("[pour] size: missing (the rectangle's two sides)")
        size = tuple(a * scale for a in _vec(po, "pour", "size", 2))
        if min(size) <= 0:
            raise CaseError(f"[pour] size: {po['size']!r} must be positive")
        if max(abs(a) for a in normal) < 1.0 - 1e-9:
            raise CaseError(f"[pour] normal: {list(po['normal'])!r}: a rectangle inlet needs "
                            "a normal along x, y or z (use shape = \"disc\" for any normal)")
    else:
        if ("diameter" in po) == ("radius" in po):
            raise CaseError("[pour] diameter: give the disc's diameter (or radius), one of them")
        dval = (_num(po, "pour", "diameter") if "diameter" in po
                else 2 * _num(po, "pour", "radius"))
        size = (dval * scale,)
    kinds = [k for k in ("flow", "velocity", "table") if k in po]
    if len(kinds) != 1:
        raise CaseError("[pour]: give exactly one of flow (m^3/s), velocity (m/s) or table "
                        f"(a file of t Q), got {kinds or 'none'}")
    kind = kinds[0]
    head = None
    table = None
    rate = 0.0
    if kind == "table":
        table = read_table(_file(base, po["table"], "[pour] table"), "[pour] table")
        if "head" in po:
            raise CaseError("[pour] head: not with a table (the table is the rate)")
    else:
        rate = _num(po, "pour", kind)
    if "head" in po:
        if kind != "flow":
            raise CaseError("[pour] head: needs flow (the rate at the empty casting)")
        head = _num(po, "pour", "head") * scale
        kind = "head"
    if "volume" in po and "time" in po:
        raise CaseError("[pour]: volume and time: give at most one (when the pour stops)")
    stop_volume = _num(po, "pour", "volume")
    stop_time = _num(po, "pour", "time")
    buffer = _int(po, "pour", "buffer", 3, 0, 10)

    # [run]
    if "dx" not in r:
        raise CaseError("[run] dx: missing (the particle spacing, metres)")
    dx = _num(r, "run", "dx")
    end = r.get("end", "time" if "time" in r else "full")
    if end not in ("full", "time"):
        raise CaseError(f"[run] end: {end!r} must be \"full\" or \"time\"")
    end_full = end_time = None
    if end == "full":
        end_full = _num(r, "run", "full", 0.99)
        if end_full > 1.0:
            raise CaseError(f"[run] full: {end_full!r} must be at most 1")
    else:
        if "time" not in r:
            raise CaseError("[run] time: missing (end = \"time\" needs it, seconds)")
        end_time = _num(r, "run", "time")
    after = _num(r, "run", "after", 0.05, allow_zero=True)
    nranks = _int(r, "run", "np", 1, 1, 4096)
    numerics = r.get("numerics", "default")
    if numerics not in NUMERICS:
        raise CaseError(f"[run] numerics: {numerics!r} must be one of {', '.join(NUMERICS)}")
    c0 = r.get("c0", "auto")
    c0 = None if c0 == "auto" else _num(r, "run", "c0")
    dump = _num(r, "run", "dump", 0.05)
    thermo = _int(r, "run", "thermo", 200, 1, 10**9)
    restart = _int(r, "run", "restart", 5000, 1, 10**9)

    thermal = None
    th = doc.get("thermal", {})
    if th.get("enabled", False) is not False:
        if th.get("enabled") is not True:
            raise CaseError(f"[thermal] enabled: {th.get('enabled')!r} must be true or false")
        for k in ("liquidus", "solidus", "latent_heat", "specific_heat", "conductivity",
                  "pour_temperature"):
            if k not in metal:
                raise CaseError(f"[metal] {k}: missing ([thermal] needs the metal's thermal "
                                "values: a preset with them, e.g. A356, or the keys)")
        thermal = {"mould_temperature": _num(th, "thermal", "mould_temperature", 200.0,
                                             positive=False),
                   "htc": _num(th, "thermal", "htc", 2000.0),
                   "stop": _num(th, "thermal", "stop", 0.5),
                   "cold_shut_margin": _num(th, "thermal", "cold_shut_margin", 10.0,
                                            positive=False)}
    probes = []
    pr = doc.get("probes", {})
    if pr:
        pts = pr.get("points")
        if not isinstance(pts, list) or not pts:
            raise _err("[probes] points", f"{pts!r} must be a list of [x, y, z] positions")
        if len(pts) > 100:
            raise _err("[probes] points", f"{len(pts)} gauges: at most 100 (a field is a dump)")
        names = pr.get("names", [f"p{k + 1}" for k in range(len(pts))])
        if (not isinstance(names, list) or len(names) != len(pts)
                or not all(isinstance(n, str) and n.isidentifier() for n in names)
                or len(set(names)) != len(names)):
            raise _err("[probes] names", f"{names!r} must be {len(pts)} distinct names "
                       "(letters, digits, _), one per point")
        for k, (n, p) in enumerate(zip(names, pts)):
            v = _vec({"points": p}, "probes", "points", 3)
            probes.append((n, tuple(a * scale for a in v)))
    return Case(path=path, stl=stl, units=units, scale=scale, rotate=rotate,
                translate=translate, casting=casting, gravity=gravity, layers=layers,
                metal=metal, metal_name=preset, centre=centre, normal=normal, shape=shape,
                size=size, rate_kind=kind, rate=rate, head=head, table=table,
                stop_volume=stop_volume, stop_time=stop_time, buffer=buffer, dx=dx,
                end_full=end_full, end_time=end_time, after=after, np=nranks,
                numerics=numerics, c0=c0, dump=dump, thermo=thermo, restart=restart,
                thermal=thermal, probes=probes)
