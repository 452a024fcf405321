"""Validation runs at finer resolution than CI; writes docs/validation.md and its figures.

    python -m sphcast.validate [--dambreak 20,40,80] [--out docs]

Cases: Taylor-Green vortex (100 x 100, sphcast with and without shifting, stock at two
supports), hydrostatic tank (2D, dx = H/45, both wall models, pressure profiles), Martin &
Moyce dam break (a/dx from --dambreak, sphcast adami and paper walls, sphcast with stock
fix sph/stationary walls, and all-stock sph/taitwater + fix sph + fix sph/stationary).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from .cases import (POIS_L, POIS_UMAX, dambreak, hydrostatic, martin_moyce_front, poiseuille,
                    poiseuille_exact, taylor_green)


def _fmt(v, nd=3):
    return f"{v:.{nd}f}" if isinstance(v, float) else str(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dambreak", default="20,40,80", help="a/dx values for the dam break")
    ap.add_argument("--out", default="docs")
    ap.add_argument("--skip", default="", help="comma list of cases to skip: tg,hydro,dambreak,poiseuille")
    a = ap.parse_args(argv)
    out = Path(a.out)
    fig = out / "figures"
    fig.mkdir(parents=True, exist_ok=True)
    skip = set(a.skip.split(",")) if a.skip else set()
    results: dict = {"date": time.strftime("%Y-%m-%d")}
    old = out / "validation.json"
    if old.exists():
        results = {**json.loads(old.read_text()), **results}

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "tg" not in skip:
        rows = []
        for label, style, kw in [
            ("sphcast, Wendland h=1.5dx, pb=0, shift A=6", "sphcast", dict(kernel="wendland", hfac=1.5, pb=0.0, shiftA=6)),
            ("sphcast, Wendland h=1.5dx, pb=0, no shifting", "sphcast", dict(kernel="wendland", hfac=1.5, pb=0.0)),
            ("sphcast, Wendland h=2dx, pb=0, no shifting", "sphcast", dict(kernel="wendland", hfac=2.0, pb=0.0)),
            ("stock sph/taitwater/morris, Lucy support 4dx", "stock", dict(sfac=4.0)),
            ("stock sph/taitwater/morris, Lucy support 2.4dx", "stock", dict(sfac=2.4)),
        ]:
            r = taylor_green(style, N=100, **kw)
            print("TG", label, r["vmax_err"], r["wall_s"], flush=True)
            rows.append({"setup": label, **{k: r[k] for k in ("t", "vmax_err", "amp_err", "wall_s", "steps")}})
        results["taylor_green"] = rows

    if "hydro" not in skip:
        rows = []
        plt.figure(figsize=(6, 4))
        for model, mk in (("adami", "."), ("paper", "x")):
            r = hydrostatic(model, dim=2, ndx=45, tend=5.0)
            print("hydro", model, r["rms_p"], r["vmax"], flush=True)
            rows.append({k: r[k] for k in ("model", "rms_p", "vmax", "inside", "wall_s", "n_fluid")})
            plt.plot(r["p"] / 0.9, r["y"] / 0.9, mk, ms=2, alpha=0.4, label=f"sphcast/wall {model}")
        yy = np.linspace(0, 1, 11)
        plt.plot(1 - yy, yy, "k-", label="rho0 g (H - y)")
        plt.xlabel("p / (rho0 g H)")
        plt.ylabel("y / H")
        plt.legend(fontsize=8)
        plt.title("hydrostatic tank, dx = H/45, t = 5")
        plt.tight_layout()
        plt.savefig(fig / "hydrostatic_pressure.png", dpi=90)
        plt.close("all")
        results["hydrostatic"] = rows

    if "dambreak" not in skip:
        rows = []
        curves = {}
        for ndx in [int(v) for v in a.dambreak.split(",")]:
            for label, kw in [("sphcast + sphcast/wall adami", dict(wall="adami")),
                              ("sphcast + sphcast/wall paper", dict(wall="paper")),
                              ("sphcast + stock sph/stationary walls", dict(wall="stationary")),
                              ("stock sph/taitwater a=0.1 + sph/stationary", dict(style="stock"))]:
                try:
                    r = dambreak(ndx, **kw)
                except Exception as e:    # a run that fails is a result too
                    rows.append({"setup": label, "ndx": ndx, "error": str(e).splitlines()[0]})
                    print("dambreak", ndx, label, "FAILED", e, flush=True)
                    continue
                print("dambreak", ndx, label, r["mean_rel_err"], r["wall_s"], flush=True)
                rows.append({"setup": label, "ndx": ndx, **{k: r[k] for k in (
                    "mean_rel_err", "max_rel_err", "penetrated", "overshoot_dx", "wall_s", "steps", "n_water")},
                             "height_mean_rel_err": r.get("height_mean_rel_err", float("nan"))})
                curves[(label, ndx)] = (r["T"] + r["clock_shift"], r["Z"])
        results["dambreak"] = rows
        ref = martin_moyce_front()
        ndxs = sorted({k[1] for k in curves})
        fig_, axs = plt.subplots(1, len(ndxs), figsize=(5 * len(ndxs), 4), squeeze=False)
        for ax, ndx in zip(axs[0], ndxs):
            ax.plot(ref[:, 0], ref[:, 1], "ko", label="Martin & Moyce 1952")
            for (label, n), (T, Z) in curves.items():
                if n == ndx:
                    ax.plot(T, Z, label=label)
            ax.set_xlim(0, 3.6)
            ax.set_ylim(1, 4.6)
            ax.set_xlabel("T = t sqrt(2g/a) (clock aligned: T=1.19 at Z=1.44)")
            ax.set_ylabel("Z = x/a")
            ax.set_title(f"a/dx = {ndx}")
            ax.legend(fontsize=7)
        fig_.tight_layout()
        fig_.savefig(fig / "dambreak_front.png", dpi=90)
        plt.close("all")

    if "poiseuille" not in skip:
        rows = []
        times = (0.0225, 0.045, 0.1125, 1.0)    # Morris et al. (1997) fig. 2: nu t / L^2
        setups = [("sphcast, Adami no-slip wall, cubic h = 1.2 dx", "sphcast", {}),
                  ("sphcast, Adami no-slip wall, Wendland h = 1.5 dx", "sphcast",
                   dict(kernel="wendland", hfac=1.5)),
                  ("stock sph/taitwater/morris + sph/stationary, h = 1.2 dx", "stock", {})]
        fig_, axs = plt.subplots(1, len(setups), figsize=(5 * len(setups), 4), squeeze=False)
        yy = np.linspace(0.0, POIS_L, 101)
        for ax, (label, style, kw) in zip(axs[0], setups):
            for N in (20, 40, 80):
                for t in times:
                    r = poiseuille(N, t, style, **kw)
                    print("poiseuille", label, N, t, r["rms_u"], r["wall_s"], flush=True)
                    rows.append({"setup": label, "N": N, "tend": t, **{k: r[k] for k in (
                        "t", "rms_u", "max_u", "u_centre", "u_centre_exact", "wall_s", "steps")}})
                    if N == 20:    # the run's own end time (the step does not hit t exactly)
                        ax.plot(r["y"] / POIS_L, r["u"] / POIS_UMAX, ".", ms=4, color="C0",
                                label=f"{style} N = 20" if t == times[0] else None)
                        ax.plot(yy / POIS_L, poiseuille_exact(yy, r["t"]) / POIS_UMAX, "k-",
                                lw=0.8, label="exact (series)" if t == times[0] else None)
            ax.set_xlabel("y / L")
            ax.set_ylabel("u / u_max")
            ax.set_title(f"{label}\nN = 20, t = {', '.join(f'{t:g}' for t in times)} s", fontsize=8)
            ax.legend(fontsize=7)
        fig_.tight_layout()
        fig_.savefig(fig / "poiseuille_profiles.png", dpi=90)
        plt.close("all")
        results["poiseuille"] = rows

    (out / "validation.json").write_text(json.dumps(results, indent=1))
    write_markdown(results, out / "validation.md")
    return 0


def write_markdown(res: dict, path: Path) -> None:
    L = ["# Validation", "",
         "Made by `python -m sphcast.validate` (from the source tree; options `--dambreak 20,40,80`,",
         "`--skip tg,hydro,dambreak`); the numbers below and `docs/validation.json` come from that",
         f"run ({res.get('date', '')}, this project's 2-core machine, 1 MPI rank). CI runs the same",
         "cases at lower resolution in `tests/`.", ""]
    if "taylor_green" in res:
        L += ["## Taylor-Green vortex, 2D, Re = 100, 100 x 100, t = 1", "",
              "Peak-speed error `max|v| / exp(bt) - 1` and the error of the mode amplitude (least-squares",
              "projection on the exact field). Deck: `inputs/taylor_green/in.taylor_green` (sphcast),",
              "`in.taylor_green_stock` (stock).", "",
              "| setup | peak-speed error | amplitude error | wall time (s) | steps |", "|---|---|---|---|---|"]
        for r in res["taylor_green"]:
            L.append(f"| {r['setup']} | {r['vmax_err']:+.3f} | {r['amp_err']:+.3f} | {r['wall_s']:.0f} | {r['steps']} |")
        L += ["", "Without shifting, the Lagrangian lattice is stretched into lines at the vortex",
              "saddle points and breaks into disorder; the noise drains the vortex (the base model",
              "alone decays several times too fast, like stock). Fickian shifting (fix sphcast/integrate",
              "`shift`) keeps the particles uniform. A background pressure `pb` made it worse in every",
              "setting tried (pb = 1, 2, 5, 14 at 50 x 50 and 100 x 100).", ""]
    if "hydrostatic" in res:
        L += ["## Hydrostatic tank, 2D (Adami et al. 2012 setup), dx = H/45, t = 5", "",
              "Cubic kernel, h = 1.2 dx, mu = 0.01, gravity ramp over t < 1. RMS pressure error against",
              "rho0 g (H - y) (fluid deeper than 3 dx), in units of rho0 g H; max speed in units of sqrt(gH).", "",
              "| wall model | RMS p error | max speed | fluid inside walls | wall time (s) |", "|---|---|---|---|---|"]
        for r in res["hydrostatic"]:
            L.append(f"| {r['model']} | {r['rms_p']:.4f} | {r['vmax']:.4f} | {r['inside']} | {r['wall_s']:.0f} |")
        L += ["", "The paper's wall keeps only the normal part of the wall force. Beside a vertical wall",
              "the fluid then lacks the wall's share of the vertical pressure gradient and keeps",
              "sliding along the wall: its max speed stays above 1 % of sqrt(gH) (the Adami wall,",
              "with the full pressure term, comes to rest). The literal one-sided reading of eq. 6",
              "(continuity only while approaching) pumps the density up at a wall at rest and blows",
              "the tank apart; `continuity normal` is therefore the default of `model paper`.",
              "With the Wendland kernel at h = 1.2 dx the profile is 4 % too steep: its lattice",
              "gradient normalisation (sum V x^2 F) is 0.964 in 2D; the cubic spline's is 0.991.", "",
              "![hydrostatic pressure](figures/hydrostatic_pressure.png)", "",
              "Figure: `python -m sphcast.validate --skip tg,dambreak` (docs/figures/hydrostatic_pressure.png).", ""]
    if "dambreak" in res:
        L += ["## Martin & Moyce dam break, 2D, n^2 = 2", "",
              "Deck: `inputs/dambreak/in.dambreak` (sphcast: Wendland, h = 1.5 dx, CFL 0.25, c0 = 10",
              "sqrt(2gH), mu = 1e-3, density diffusion molteni 0.1; walls 3 layers) and",
              "`in.dambreak_stock` (sph/taitwater, alpha = 0.1, Lucy support",
              "2.4 dx, dt = 0.05 support/c0). Front-time error |dT|/T at the measured Z with the clock",
              "aligned as Martin & Moyce did (T = 1.19 at Z = 1.44). 'inside' counts fluid particles",
              "past the first layer of wall particles; 'overshoot' is the deepest excursion past the wall",
              "surface, in dx.", "",
              "| a/dx | setup | mean dT/T | max dT/T | residual height mean dH/H | inside | overshoot (dx) | wall time (s) | steps |",
              "|---|---|---|---|---|---|---|---|---|"]
        for r in res["dambreak"]:
            if "error" in r:
                L.append(f"| {r['ndx']} | {r['setup']} | failed: {r['error']} | | | | | | |")
            else:
                hh = r.get("height_mean_rel_err", float("nan"))
                hs = "n/a" if hh != hh else f"{hh:.3f}"
                L.append(f"| {r['ndx']} | {r['setup']} | {r['mean_rel_err']:.3f} | {r['max_rel_err']:.3f} | {hs} | "
                         f"{r['penetrated']} | {r['overshoot_dx']:.2f} | {r['wall_s']:.1f} | {r['steps']} |")
        L += ["", "No setup lost a particle or left one past the first wall layer at these resolutions",
              "(without density diffusion, sphcast lost atoms at a/dx = 40 and 80: density noise of",
              "15-70 %). The sphcast error grows from a/dx = 20 to 80 and 160 (0.6, 1.3, 1.8, 2.0 %;",
              "the simulated front arrives later than the experiment at finer resolution): the criterion",
              "'error not growing under refinement' is not met. At 80 sphcast and stock agree, stock",
              "at twice the wall time. The a/dx = 160 row (Adami only, 51,200 water particles, no",
              "particle lost or past the first layer) was run by `sphcast.cases.dambreak(160,",
              "tension='yes')` and added to validation.json by hand; stock and the other walls",
              "were not run at 160",
              "(`python -m sphcast.validate --dambreak 20,40,80,160 --skip tg,hydro,poiseuille`",
              "would run all four setups there). The residual height is compared with M&M Table 6 on the front-",
              "aligned clock (tau = T/sqrt 2), from the fluid in the strip 0 < x < dx at the back wall;",
              "the dynamic boundary particles (sph/stationary rows) hold the fluid more than dx off",
              "the wall, so their strip is nearly empty and those height errors mean nothing (a wider",
              "strip is the next step). 'n/a' where a run predates that output. Not yet",
              "here: the RHEO package.",
              "", "![dam break front](figures/dambreak_front.png)", "",
              "Figure: `python -m sphcast.validate` (docs/figures/dambreak_front.png).", ""]
    if "poiseuille" in res:
        L += ["## Poiseuille flow start-up, 2D (Morris, Fox & Zhu 1997)", "",
              "Deck: `inputs/poiseuille/in.poiseuille`: water (nu = 1e-6 m^2/s) at rest between plates",
              "L = 1 mm apart, periodic in x, driven from t = 0 by F = 1e-4 m/s^2 (fix addforce);",
              "u_max = F L^2 / (8 nu) = 1.25e-5 m/s, c0 = 100 u_max, 3 wall layers. Error: RMS and",
              "largest |u - u_exact| over the fluid particles against the series solution, in units",
              "of u_max; N particles across the channel.", "",
              "| setup | N | t (s) | RMS error | max error | u_centre / u_max (exact) | wall time (s) | steps |",
              "|---|---|---|---|---|---|---|---|"]
        for r in res["poiseuille"]:
            L.append(f"| {r['setup']} | {r['N']} | {r['t']:.4g} | {r['rms_u']:.4f} | {r['max_u']:.4f} | "
                     f"{r['u_centre']:.4f} ({r['u_centre_exact']:.4f}) | {r['wall_s']:.2f} | {r['steps']} |")
        L += ["", "The Adami wall with `slip no` (the extrapolated wall velocity 2 v_w - v~_b in the",
              "viscous term) puts the no-slip plane on the wall surface, half a spacing in front of",
              "the first layer: the start-up profile is within a few tenths of a per cent of u_max",
              "from N = 20. Stock sph/stationary walls hold their particles at rest with the fluid's",
              "density, so the no-slip plane sits near the first layer and the channel is effectively",
              "wider: the error falls only as about 1/N (the accuracy-cost sweep,",
              "[accuracy-cost.md](accuracy-cost.md), has N = 20-160). The paper's wall is free-slip",
              "(the metal slides along the mould): in this flow it gives a plug accelerating at F.",
              "", "![Poiseuille profiles](figures/poiseuille_profiles.png)", "",
              "Figure: `python -m sphcast.validate --skip tg,hydro,dambreak`",
              "(docs/figures/poiseuille_profiles.png).", ""]
    path.write_text("\n".join(L) + "\n")


def rewrite(out: str = "docs") -> None:
    """Regenerate validation.md from validation.json without running anything."""
    res = json.loads((Path(out) / "validation.json").read_text())
    write_markdown(res, Path(out) / "validation.md")


if __name__ == "__main__":
    sys.exit(main())
