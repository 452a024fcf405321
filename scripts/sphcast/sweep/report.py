"""Accuracy against cost from ``sphcast batch`` results: writes docs/accuracy-cost.md.

    sphcast report RESULTS_DIR [RESULTS_DIR ...] [--out docs/accuracy-cost.md]

For each results folder (``summary.csv`` and ``sweep.toml`` of a batch): a log-log plot of
each case's error against its reference (``ref_error``) over its wall time, one line per
setup (the case's variables but the resolution) through its resolutions, the Pareto front
(no other case both cheaper and more accurate) marked; the cheapest case under a few error
tolerances; what halving the error costs along each setup's resolutions; a table of every
case; and the commands that regenerate it all.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shlex
import sys
import time
from pathlib import Path

RESOLUTION_VARS = ("ndx", "N")            # the decks' resolution variables
TOLERANCES = (0.05, 0.02, 0.01, 0.005)


def _num(s) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return float("nan")


def load(results: Path) -> dict:
    """Cases of one results folder: rows of summary.csv with numbers parsed, plus the
    sweep's name and what its error measures."""
    rows = list(csv.DictReader(open(results / "summary.csv")))
    if not rows:
        raise SystemExit(f"sphcast report: error: {results}/summary.csv has no cases")
    varnames = [c[4:] for c in rows[0] if c.startswith("var:")]
    varying = [v for v in varnames if len({r[f"var:{v}"] for r in rows}) > 1]
    res = next((v for v in RESOLUTION_VARS if v in varnames), None)
    kind, machines, dates = "", set(), set()
    for r in rows:
        mf = results / "cases" / r["case"] / "metrics.json"
        if mf.exists():
            m = json.loads(mf.read_text())
            kind = kind or m.get("ref_error_kind") or ""
            if m.get("machine"):
                machines.add(m["machine"])
            if m.get("finished"):
                dates.add(m["finished"][:10])
    name = results.name
    sweep = results / "sweep.toml"
    if sweep.exists():
        try:
            import tomllib
        except ModuleNotFoundError:
            import tomli as tomllib
        name = tomllib.loads(sweep.read_text()).get("name", name)
    for r in rows:
        r["err"] = _num(r.get("ref_error"))
        r["wall"] = _num(r.get("wall_s"))
        r["res"] = r.get(f"var:{res}", "") if res else ""
        parts = [r["group"]] if r["group"] else []
        parts += [f"{v}={r[f'var:{v}']}" for v in varying if v != res and r[f"var:{v}"]]
        r["setup"] = " ".join(parts) or r["deck"]
    return {"dir": results, "name": name, "rows": rows, "res": res, "kind": kind,
            "varying": varying, "machines": sorted(machines), "dates": sorted(dates)}


def pareto(points: list[dict]) -> list[dict]:
    """The cases no other case beats in both wall time and error, cheapest first."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p["wall"], p["err"])):
        if p["err"] < best:
            front.append(p)
            best = p["err"]
    return front


def halving_cost(pts: list[dict]) -> str:
    """Wall-time factor that halves the error along one setup's resolutions, from the last
    two (finest) of them: err ~ wall^s gives 2^(-1/s)."""
    pts = sorted(pts, key=lambda p: _num(p["res"]))
    if len(pts) < 2:
        return "one resolution only"
    a, b = pts[-2], pts[-1]
    if not (a["err"] > 0 and b["err"] > 0 and b["wall"] > a["wall"] > 0):
        return "n/a"
    s = math.log(b["err"] / a["err"]) / math.log(b["wall"] / a["wall"])
    tag = f"{a['res']} → {b['res']}: error x{b['err'] / a['err']:.2f} for time x{b['wall'] / a['wall']:.1f}"
    if s >= -1e-3:
        return f"{tag}; finer is not better here"
    cost = 2 ** (-1 / s)
    if b["err"] / a["err"] > 0.9 or cost > 1e4:
        # the error has levelled off: a rate this slow says refinement alone will not halve it
        return f"{tag}; the error has levelled off: refining alone will not halve it"
    return f"{tag}; halving the error costs x{cost:.0f} in time"


def choice_rows(ok: list[dict], varying: list[str], res: str | None) -> list[str]:
    """Table rows: for each varying choice (not the resolution) and each of its values,
    error and time ratios against its first value over otherwise identical cases."""
    out = []
    for v in varying:
        if v == res:
            continue
        vals = list(dict.fromkeys(p[f"var:{v}"] for p in ok if p[f"var:{v}"]))
        if len(vals) < 2:
            continue
        others = [u for u in varying if u != v]

        def key(p):
            return (p["group"], tuple(p[f"var:{u}"] for u in others))

        base = {key(p): p for p in ok if p[f"var:{v}"] == vals[0]}
        for w in vals[1:]:
            le, lt = [], []
            for p in ok:
                b = base.get(key(p))
                if p[f"var:{v}"] == w and b is not None:
                    le.append(math.log(p["err"] / b["err"]))
                    lt.append(math.log(p["wall"] / b["wall"]))
            if le:
                out.append(f"| {v} = {w} | {vals[0]} | {math.exp(sum(le) / len(le)):.2f} | "
                           f"{math.exp(sum(lt) / len(lt)):.2f} | {len(le)} |")
    return out


def plot(sw: dict, ok: list[dict], front: list[dict], png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setups = list(dict.fromkeys(p["setup"] for p in ok))
    cmap = plt.get_cmap("tab20")
    fig, ax = plt.subplots(figsize=(9, 5.5))
    for i, s in enumerate(setups):
        pts = sorted((p for p in ok if p["setup"] == s), key=lambda p: _num(p["res"]))
        ax.plot([p["wall"] for p in pts], [p["err"] for p in pts], "-o", ms=4, lw=1,
                color=cmap(i % 20), label=s)
    ax.step([p["wall"] for p in front], [p["err"] for p in front], "k--", where="post", lw=1)
    ax.plot([p["wall"] for p in front], [p["err"] for p in front], "o", ms=10, mfc="none",
            mec="k", label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    from matplotlib.ticker import FuncFormatter

    def label(v, _):    # 1, 2, 5 of each decade; nothing else
        lead = round(v / 10 ** math.floor(math.log10(v)), 6) if v > 0 else 0
        return f"{v:g}" if lead in (1, 2, 5) else ""

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(label))
        axis.set_minor_formatter(FuncFormatter(label))
    ax.set_xlabel("wall time of the case (s)")
    ax.set_ylabel(sw["kind"] or "ref_error")
    res = sw["res"] or "resolution"
    ax.set_title(f"{sw['name']}: error against cost (lines join {res} of one setup)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=90)
    plt.close(fig)


def _g(v, nd=4) -> str:
    return "" if not isinstance(v, float) or not math.isfinite(v) else f"{v:.{nd}g}"


def section(sw: dict, out_md: Path, figdir: Path) -> list[str]:
    rows = sw["rows"]
    ok = [r for r in rows if r["status"] == "ok" and r["err"] > 0 and r["wall"] > 0
          and math.isfinite(r["err"])]
    bad = [r for r in rows if r["status"] not in ("ok", "pending")]
    pending = [r for r in rows if r["status"] == "pending"]
    front = pareto(ok)
    png = figdir / f"accuracy_cost_{sw['name']}.png"
    plot(sw, ok, front, png)
    rel = Path(png).resolve().relative_to(out_md.parent.resolve()) if png.resolve().is_relative_to(
        out_md.parent.resolve()) else png
    res = sw["res"] or "resolution"
    L = [f"## {sw['name']}", "",
         f"{len(rows)} cases, {len(ok)} ok, {len(bad)} failed"
         + (f", {len(pending)} not run" if pending else "")
         + f". Error: {sw['kind'] or 'ref_error'}.",
         "Wall time: the case's deck and run (LAMMPS start-up excluded)"
         + (f", measured {' to '.join(dict.fromkeys([sw['dates'][0], sw['dates'][-1]]))}"
            if sw["dates"] else "")
         + (f" on {'; '.join(sw['machines'])}" if sw["machines"] else "") + ".", "",
         f"![error against wall time]({rel})", "",
         "### Cheapest setup for a given tolerance", "",
         "| tolerance | cheapest case | " + res + " | error | wall time (s) |", "|---|---|---|---|---|"]
    for tol in TOLERANCES:
        under = [p for p in ok if p["err"] <= tol]
        if under:
            p = min(under, key=lambda p: p["wall"])
            L.append(f"| {tol:g} | {p['setup']} | {p['res']} | {_g(p['err'])} | {_g(p['wall'], 3)} |")
        else:
            L.append(f"| {tol:g} | none reaches it | | | |")
    L += ["", "### What each choice changes", "",
          f"At the same {res} and the same other choices: the geometric mean, over the pairs of "
          "cases that differ in this choice only, of the error ratio and the wall-time ratio "
          "against the first value.", "",
          "| choice | against | error x | time x | pairs |", "|---|---|---|---|---|"]
    L += choice_rows(ok, sw["varying"], sw["res"])
    L += ["", "### What halving the error costs", "",
          f"Along each setup's {res} (its two finest), the error's change against the time's, and "
          "the time factor that would halve the error at that rate.", "",
          "| setup | change |", "|---|---|"]
    for s in dict.fromkeys(p["setup"] for p in ok):
        L.append(f"| {s} | {halving_cost([p for p in ok if p['setup'] == s])} |")
    if front:
        L += ["", "Pareto front (cheapest first): " + "; ".join(
            f"{p['setup']} at {res} = {p['res']} ({_g(p['err'], 3)}, {_g(p['wall'], 3)} s)"
            for p in front) + "."]
    L += ["", "### All cases", "",
          f"| setup | {res} | error | wall time (s) | steps | particles | ns per pair | Pareto |",
          "|---|---|---|---|---|---|---|---|"]
    fr = {id(p) for p in front}
    for p in sorted(ok, key=lambda p: (p["setup"], _num(p["res"]))):
        L.append(f"| {p['setup']} | {p['res']} | {_g(p['err'])} | {_g(p['wall'], 3)} | "
                 f"{p.get('steps', '')} | {p.get('particles', '')} | {_g(_num(p.get('ns_per_pair')), 3)} | "
                 f"{'yes' if id(p) in fr else ''} |")
    if bad:
        L += ["", "Failed cases:", ""]
        for p in bad:
            L.append(f"- {p['setup']}, {res} = {p['res']}: {p['status']}: {p['message']}")
    if pending:
        L += ["", "Not run (yet): " + "; ".join(f"{p['setup']}, {res} = {p['res']}"
                                                for p in pending) + "."]
    sweep = sw["dir"] / "sweep.toml"
    L += ["", "Regenerate:", "", "```",
          f"sphcast batch {shlex.quote(str(_shipped(sweep)))} --out {shlex.quote(str(sw['dir']))} --jobs 1",
          f"sphcast report {shlex.quote(str(sw['dir']))}",
          "```", ""]
    return L


def _shipped(sweep: Path) -> Path:
    """The shipped sweep file whose text the results folder's copy has, else the copy."""
    here = Path(__file__).resolve()
    text = sweep.read_text() if sweep.exists() else None
    for base in (Path.cwd(), *here.parents):
        d = base / "inputs" / "sweeps"
        if d.is_dir():
            for f in sorted(d.glob("*.toml")):
                if text is not None and f.read_text() == text:
                    try:
                        return f.resolve().relative_to(Path.cwd())
                    except ValueError:
                        return f
    return sweep


def casting_section(path: Path) -> list[str]:
    """A casting case's resolution study (its resolution.json) as a section: the casting
    answers against dx with each run's wall time (sphcast.casting.resolution's table)."""
    from ..casting.resolution import markdown

    res = json.loads(path.read_text())
    body = markdown(res).splitlines()
    rows = res["rows"]
    walls = [r["wall_s"] for r in rows if r.get("wall_s")]
    words = res.get("command", "").split()
    name = res.get("case") or (Path(words[2]).stem if len(words) > 2 and words[1] == "fill"
                               else path.parent.name)
    L = [f"## casting: {name}", ""]
    dxs = ", ".join(f"{r['dx'] * 1e3:g}" for r in rows)
    L += ["The casting's answers against dx, each run's wall time beside them "
          f"({len(rows)} runs, {dxs} mm"
          + (f"; {min(walls):.0f} to {max(walls):.0f} s of wall time" if walls else "")
          + "). Pick the coarsest dx whose answers are within the tolerance you need of the "
          "finest run's: a value marked * is within the two finest runs' spread.", ""]
    L += body[2:]          # the table, without the study's own title
    return L + [""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="sphcast report", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="*", help="results folders of sphcast batch")
    ap.add_argument("--casting", nargs="+", default=[], metavar="JSON",
                    help="resolution studies of casting cases (OUT/resolution.json of "
                         "sphcast fill CASE --dx D1,D2,...), each a section")
    ap.add_argument("--out", default="docs/accuracy-cost.md")
    ap.add_argument("--figures", default=None, help="folder of the PNGs (default: OUT's folder/figures)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    figdir = Path(a.figures) if a.figures else out.parent / "figures"
    if not a.results and not a.casting:
        ap.error("give results folders of sphcast batch, --casting JSON, or both")
    for f in a.casting:
        if not Path(f).is_file():
            print(f"sphcast report: error: --casting {f}: no such file (a resolution.json of "
                  "sphcast fill CASE --dx D1,D2,...)", file=sys.stderr)
            return 2
    sweeps = []
    for d in a.results:
        d = Path(d)
        if not (d / "summary.csv").exists():
            print(f"sphcast report: error: {d}: no summary.csv (not a sphcast batch results folder)",
                  file=sys.stderr)
            return 2
        sweeps.append(load(d))
    L = ["# Accuracy against cost", "",
         "Each case of a sweep (`sphcast batch`, [batch.md](batch.md)) is scored by its error "
         "against its reference and its wall time. A setup is a choice of everything but the "
         "resolution; its line joins its resolutions. The Pareto front holds the cases that no "
         "other case beats in both time and error.", "",
         f"Written by `sphcast report {' '.join(shlex.quote(str(s['dir'])) for s in sweeps)}"
         + "".join(f" --casting {shlex.quote(str(f))}" for f in a.casting[:1])
         + "".join(f" {shlex.quote(str(f))}" for f in a.casting[1:])
         + f"{'' if a.out == 'docs/accuracy-cost.md' else ' --out ' + shlex.quote(a.out)}` on "
         f"{time.strftime('%Y-%m-%d')}.", ""]
    for sw in sweeps:
        L += section(sw, out, figdir)
    for f in a.casting:
        L += casting_section(Path(f))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(L))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
