"""The mound over the ingate (surface in the middle minus at the sides) against the plate's
fill for two or more plate runs (their summary.json, written by ``sphcast fill``), e.g. the
constant pour and the falling-head pour (in.plate ``-var pour head``), with the means over
each fifth of the plate's fill and, for a falling-head run, the stagnation-head scaling of
a constant run's curve: mound x Q(hm)^2 / Q^2 = mound x (1 - hm/Hb).

    sphcast mound-compare OUT1 OUT2 ... --labels "constant Q" "falling head" \
        -o mound_pour.png
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

WINDOWS = [(0.05, 0.25), (0.25, 0.45), (0.45, 0.65), (0.65, 0.85), (0.85, 0.95)]
PLATE_HEIGHT = 0.040


def window_means(pf: np.ndarray, m: np.ndarray) -> list[float]:
    out = []
    for a, b in WINDOWS:
        k = (pf >= a) & (pf < b)
        out.append(float(m[k].mean()) if k.any() else float("nan"))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("outs", nargs="+", type=Path, help="sphcast fill output folders")
    ap.add_argument("--labels", nargs="+", default=None)
    ap.add_argument("-o", "--output", type=Path, required=True, help="PNG to write")
    a = ap.parse_args(argv)
    labels = a.labels or [p.name for p in a.outs]
    if len(labels) != len(a.outs):
        ap.error("one label per output folder")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.4), constrained_layout=True)
    const = None
    rows = []
    for out, lab in zip(a.outs, labels):
        s = json.loads((out / "summary.json").read_text())
        mc = s["mound_curve"]
        pf = np.array(mc["plate_fraction"])
        m = 1e3 * np.array(mc["middle_minus_sides"])
        line, = ax.plot(100 * pf, m, ".-", ms=3, lw=0.7, label=f"{lab} (each frame)")
        wm = window_means(pf, m)
        for (lo, hi), v in zip(WINDOWS, wm):
            ax.plot([100 * lo, 100 * hi], [v, v], "-", lw=2.2, color=line.get_color(), alpha=0.7)
        for p_, name in zip(s["instants"], ("t1", "t2", "t3", "t4")):
            ax.plot(100 * p_["plate_fraction"], 1e3 * p_["middle_minus_sides"], "o", ms=6,
                    color=line.get_color())
            ax.annotate(name, (100 * p_["plate_fraction"], 1e3 * p_["middle_minus_sides"]),
                        textcoords="offset points", xytext=(4, 4), fontsize=8)
        rows.append((lab, s.get("pour", "constant"), wm,
                     [1e3 * p_["middle_minus_sides"] for p_ in s["instants"]]))
        if s.get("pour", "constant") == "constant" and const is None:
            const = wm
        elif s.get("pour") == "head" and const is not None:
            hb = s["head"]
            mid = np.array([0.5 * (lo + hi) for lo, hi in WINDOWS])
            pred = np.array(const) * (1.0 - mid * PLATE_HEIGHT / hb)
            ax.plot(100 * mid, pred, "kx", ms=7,
                    label=f"constant's fifths x (1 - hm/Hb), Hb = {1e3 * hb:g} mm")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("plate filled (%)")
    ax.set_ylabel("middle minus sides (mm)")
    ax.legend(fontsize=7)
    cmd = "sphcast mound-compare " + " ".join(shlex.quote(str(p)) for p in a.outs)
    ax.set_title("Mound over the ingate: bars are the means over each fifth of the fill\n"
                 f"Made by: {cmd}", fontsize=7)
    a.output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.output, dpi=110)
    plt.close(fig)
    for lab, pour, wm, inst in rows:
        print(f"{lab} ({pour}): fifths " + " ".join(f"{v:+.2f}" for v in wm)
              + " mm; t1..t4 " + " ".join(f"{v:+.2f}" for v in inst) + " mm")
    print(f"wrote {a.output}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
