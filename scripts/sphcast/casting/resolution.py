"""``sphcast fill CASE --dx D1,D2,...``: the casting answers against the particle spacing,
with each run's wall time, so that a user can pick dx for a tolerance.

Each spacing runs into ``OUT/dx_<mm>/`` (a complete case folder: a finished one is kept, an
unfinished one resumed). ``OUT/resolution.json`` and ``OUT/resolution.md`` hold the table;
a difference from the finest run counts as *within the spread* when it is no larger than
the difference between the two finest runs.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

from ..io import write_atomic

#: The answers compared: (summary key or path, label, unit).
ANSWERS = (
    ("casting_full_time", "casting full", "s"),
    ("fill_time_99", "cavity 99 %", "s"),
    ("risk_volume_fraction", "filled under risk", ""),
    ("max_surface_speed.value", "fastest surface", "m/s"),
    ("last_filled_location.time", "last fill time", "s"),
    ("mass_balance", "mass in / injected", ""),
    ("instants.1.surface_height_range", "surface spread at 50 %", "units"),
    ("instants.2.surface_height_range", "surface spread at 75 %", "units"),
)


def _get(s: dict, key: str):
    for k in key.split("."):
        if isinstance(s, list) and k.isdigit():
            s = s[int(k)] if int(k) < len(s) else None
        else:
            s = s.get(k) if isinstance(s, dict) else None
    return s


def study(case, dxs, out: Path, args, cmd: str) -> dict:
    from .run import _mm, run_with, status

    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for dx in sorted(dxs, reverse=True):
        d = out / f"dx_{_mm(dx)}"
        st = status(d)
        if st.get("state") == "complete" and st.get("dx") == dx:
            s = json.loads((d / "summary.json").read_text())
        else:
            resume = bool(st) and st.get("state") in ("running", "failed", "interrupted")
            s = run_with(dataclasses.replace(case, dx=dx), d, args.np,
                         progress=not args.quiet, resume=resume, command=cmd)
        rows.append({"dx": dx, "wall_s": status(d).get("wall_s"), "summary": s})
    table = compare(rows)
    res = {"command": cmd, "date": time.strftime("%Y-%m-%d"), "units": case.units,
           "rows": table}
    write_atomic(out / "resolution.json", json.dumps(res, indent=1) + "\n")
    write_atomic(out / "resolution.md", markdown(res))
    return res


def compare(rows) -> list[dict]:
    """Each run's answers, and per answer whether its difference from the finest run is
    within the two finest runs' spread."""
    fine = rows[-1]["summary"]
    second = rows[-2]["summary"] if len(rows) > 1 else fine
    out = []
    for r in rows:
        s = r["summary"]
        ans = {}
        for key, _, _ in ANSWERS:
            v, f, g = _get(s, key), _get(fine, key), _get(second, key)
            within = None
            if None not in (v, f, g):
                within = abs(v - f) <= abs(g - f) + 1e-12
            ans[key] = {"value": v, "within_spread": within}
        out.append({"dx": r["dx"], "wall_s": r["wall_s"],
                    "last_filled_position": _get(s, "last_filled_location.position"),
                    "answers": ans})
    return out


def markdown(res: dict) -> str:
    units = res.get("units", "the case's units")

    def unit(u: str) -> str:      # "units": the case file's length unit
        return f" ({units if u == 'units' else u})" if u else ""

    head = "| dx (mm) | wall time (s) | " + " | ".join(
        f"{lab}{unit(u)}" for _, lab, u in ANSWERS) + " | last filled at |"
    lines = [f"# Resolution study: {res['rows'][0]['dx'] * 1e3:g} to "
             f"{res['rows'][-1]['dx'] * 1e3:g} mm", "",
             f"Made by: `{res['command']}` on {res['date']}. A value marked * differs from "
             "the finest run's by no more than the two finest runs differ (within their "
             "spread).", "", head, "|" + "---|" * (len(ANSWERS) + 3)]
    for r in res["rows"]:
        cells = []
        for key, _, _ in ANSWERS:
            a = r["answers"][key]
            v = a["value"]
            cells.append("n/a" if v is None else f"{v:.4g}" + ("*" if a["within_spread"] else ""))
        pos = r["last_filled_position"]
        w = r["wall_s"]
        lines.append(f"| {r['dx'] * 1e3:g} | {'n/a' if w is None else f'{w:.0f}'} | "
                     + " | ".join(cells) + " | "
                     + ("n/a" if not pos else "(" + ", ".join(f"{p:.3g}" for p in pos) + ")")
                     + " |")
    return "\n".join(lines) + "\n"
