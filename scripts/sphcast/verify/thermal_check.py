"""fix sphcast/thermal against exact solutions; writes docs/figures/thermal_*.png.

    sphcast thermal-check [--out docs]
    sphcast thermal-check --plate PLATE_OUT     (plot a plate run's last dump)

Cases (inputs/thermal/in.bar, a quasi-1D 2D bar of particles at rest, dx = 1 mm,
rho = 1000 kg/m^3, cp = 1000 J/kg/K, k = 1 W/m/K, so alpha = 1e-6 m^2/s):

* ``erf``: two halves at 100 and 0 (no phase change, insulated ends far away) against
  T = 50 + 50 erf((x0 - x) / (2 sqrt(alpha t))).
* ``stefan``: liquid at Ti = 20 next to a chill held at Tb = -100 (wall ... perfect), pure
  metal melting at Tm = 0, L = 1e5 J/kg (Stefan numbers St_s = cp (Tm - Tb)/L = 1,
  St_l = cp (Ti - Tm)/L = 0.2): the solid thickness X = sum fs V / L_y against the
  two-phase Neumann solution X = 2 lambda sqrt(alpha t), lambda the root of
      St_s exp(-l^2) / erf(l) - St_l exp(-l^2) / erfc(l) = l sqrt(pi)
  (Carslaw & Jaeger 1959, section 11.2; equal properties in both phases).
* ``newton``: a thin slab (6 dx) at 100 next to a wall at 0 with htc 100 W/m^2/K and
  k = 100 (Biot number htc L/k = 0.006): the heat flow of the first step against
  htc A (T - Tw) and the mean temperature against Tw + (T0 - Tw) exp(-htc t/(rho cp L)).

The functions return the errors that tests/test_thermal.py asserts.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from .. import lammps as make_lammps
from ..io import find_input as find_deck

RHO, CP, K = 1000.0, 1000.0, 1.0
ALPHA = K / (RHO * CP)
DX = 0.001


def neumann_lambda(st_s: float, st_l: float) -> float:
    """Root of St_s e^{-l^2}/erf(l) - St_l e^{-l^2}/erfc(l) = l sqrt(pi) (two-phase Neumann)."""
    from scipy.optimize import brentq
    from scipy.special import erf, erfc

    f = lambda l: (st_s * math.exp(-l * l) / erf(l) - st_l * math.exp(-l * l) / erfc(l)
                   - l * math.sqrt(math.pi))
    return brentq(f, 1e-8, 5.0, xtol=1e-14)


def erf_profile(x, t, x0, t_left, t_right, alpha=ALPHA):
    from scipy.special import erf

    return 0.5 * (t_left + t_right) + 0.5 * (t_left - t_right) * erf((x0 - np.asarray(x)) / (2.0 * math.sqrt(alpha * t)))


def open_bar(vars: dict, log: str = "none"):
    """The bar deck under the lammps module (vars: the deck's index variables)."""
    args = ["-screen", "none", "-log", log, "-nocite"]
    for k, v in vars.items():
        args += ["-var", str(k), str(v)]
    l = make_lammps(args)
    l.file(str(find_deck("thermal/in.bar")))
    return l


def metal_state(l, fix: str = "th") -> dict:
    """x, T, fs of the metal (type 1) on this rank, sorted by x then y."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

    n = l.extract_setting("nlocal")
    x = np.array(l.numpy.extract_atom("x")[:n, :2])
    typ = np.array(l.numpy.extract_atom("type")[:n])
    tf = np.array(l.numpy.extract_fix(fix, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n, :2])
    m = typ == 1
    order = np.lexsort((x[m, 1], x[m, 0]))
    return {"x": x[m][order, 0], "y": x[m][order, 1], "T": tf[m][order, 0],
            "fs": tf[m][order, 1]}


def column_mean(s: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T and fs averaged over each column of particles (same x)."""
    xr = np.round(s["x"] / DX * 2.0) / 2.0 * DX
    xs = np.unique(xr)
    T = np.array([s["T"][xr == v].mean() for v in xs])
    fs = np.array([s["fs"][xr == v].mean() for v in xs])
    return xs, T, fs


def erf_case(kernel: str = "cubic", nx: int = 120, times=(50.0, 100.0), dt: float = 0.1,
             hfac: float = 1.2) -> dict:
    """Two halves at 100 / 0: max |T - T_erf| / 100 at each time."""
    x0 = 0.5 * nx * DX
    th = f"pour 0 init v_T0 k {K} cp {CP} latent 0 liquidus -1000 solidus -1000 stop none viscosity none"
    l = open_bar({"nx": nx, "kernel": kernel, "h": hfac * DX, "th": th, "dt": dt,
                  "init": f"100.0*(x<{x0})"})
    out = {"kernel": kernel, "nx": nx, "hfac": hfac, "dt": dt, "times": [], "err": [],
           "profiles": []}
    done = 0.0
    for t in times:
        n = int(round((t - done) / dt))
        l.command(f"run {n}")
        done += n * dt
        s = metal_state(l)
        xs, T, _ = column_mean(s)
        ex = erf_profile(xs, done, x0, 100.0, 0.0)
        out["times"].append(done)
        out["err"].append(float(np.abs(T - ex).max() / 100.0))
        out["profiles"].append((xs.tolist(), T.tolist(), ex.tolist()))
    l.close()
    out["max_err"] = max(out["err"])
    return out


def stefan_case(kernel: str = "cubic", nx: int = 80, times=(100.0, 200.0, 300.0, 400.0),
                dt: float = 0.1, hfac: float = 1.2, ny: int = 6, mush: float = 0.0) -> dict:
    """Solid thickness against the Neumann solution at each time: relative errors.
    mush > 0 spreads the melting over Tm +- mush/2 (liquidus / solidus)."""
    ti, tb, tm, L = 20.0, -100.0, 0.0, 1.0e5
    lam = neumann_lambda(CP * (tm - tb) / L, CP * (ti - tm) / L)
    th = (f"pour {ti} k {K} cp {CP} latent {L} liquidus {tm + 0.5 * mush} solidus {tm - 0.5 * mush} "
          f"stop none viscosity none wall wall {tb} perfect")
    l = open_bar({"nx": nx, "ny": ny, "kernel": kernel, "h": hfac * DX, "th": th, "dt": dt})
    out = {"kernel": kernel, "nx": nx, "hfac": hfac, "dt": dt, "lambda": lam, "times": [],
           "X": [], "X_exact": [], "err": [], "profiles": []}
    done = 0.0
    ly = ny * DX
    for t in times:
        n = int(round((t - done) / dt))
        l.command(f"run {n}")
        done += n * dt
        s = metal_state(l)
        X = float(s["fs"].sum() * DX * DX / ly)
        Xe = 2.0 * lam * math.sqrt(ALPHA * done)
        out["times"].append(done)
        out["X"].append(X)
        out["X_exact"].append(Xe)
        out["err"].append(abs(X / Xe - 1.0))
        xs, T, fs = column_mean(s)
        out["profiles"].append((xs.tolist(), T.tolist(), fs.tolist()))
    l.close()
    out["max_err"] = max(out["err"])
    return out


def stefan_exact_T(x, t, lam, ti=20.0, tb=-100.0, tm=0.0, alpha=ALPHA):
    """The Neumann temperature field: solid 0 < x < X, liquid beyond."""
    from scipy.special import erf, erfc

    x = np.asarray(x)
    eta = x / (2.0 * math.sqrt(alpha * t))
    sol = tb + (tm - tb) * erf(eta) / erf(lam)
    liq = ti - (ti - tm) * erfc(eta) / erfc(lam)
    return np.where(eta < lam, sol, liq)


def newton_case(kernel: str = "cubic", nx: int = 6, ny: int = 4, htc: float = 100.0,
                k: float = 100.0, dt: float = 1.0e-3, t_end: float = 30.0, chunk: int = 3000) -> dict:
    """Thin slab at 100 cooling into a wall at 0: first-step heat flow against htc A dT,
    mean temperature against Newton's law, and the energy balance."""
    th = (f"pour 100 k {k} cp {CP} latent 0 liquidus -1000 solidus -1000 stop none "
          f"viscosity none wall wall 0 {htc}")
    l = open_bar({"nx": nx, "ny": ny, "kernel": kernel, "th": th, "dt": dt})
    ly = ny * DX
    l.command("run 1")
    q1 = l.numpy.extract_fix("th", 0, 1, 6)
    q_exact = htc * ly * 100.0
    e0 = RHO * nx * DX * ly * CP * (100.0 + 1000.0)    # H = cp (T - Ts), Ts = -1000
    tau = RHO * CP * nx * DX / htc
    times, Tm, Te, bal = [], [], [], []
    step = 1
    while step * dt < t_end - 1e-9:
        l.command(f"run {chunk}")
        step += chunk
        t = step * dt
        times.append(t)
        Tm.append(l.numpy.extract_fix("th", 0, 1, 0))
        Te.append(100.0 * math.exp(-t / tau))
        bal.append((l.numpy.extract_fix("th", 0, 1, 8) + l.numpy.extract_fix("th", 0, 1, 7)) / e0 - 1.0)
    l.close()
    err = [abs((a - b) / b) for a, b in zip(Tm, Te)]
    return {"kernel": kernel, "htc": htc, "k": k, "biot": htc * nx * DX / k, "q1": q1,
            "q_exact": q_exact, "q_err": abs(q1 / q_exact - 1.0), "times": times, "T": Tm,
            "T_exact": Te, "err": err, "max_err": max(err), "energy": max(abs(b) for b in bal)}


def read_dump(path: Path) -> tuple[float, dict]:
    """The last snapshot of a LAMMPS text dump: (timestep, columns) (sphcast.io's reader)."""
    from ..io import read_dump as last

    d = last(path)
    return float(d["step"]), d


def plot_plate(folder: Path, png: Path, fix: str = "therm") -> dict:
    """Temperature and solid fraction of the plate's last metal dump (x-z view, the particles
    through the thickness overlaid), from a run of in.plate -var thermal yes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    dumps = sorted(folder.glob("metal.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    if not dumps:
        raise FileNotFoundError(f"no metal.*.dump in {folder}")
    step, d = read_dump(dumps[-1])
    T, fs = d[f"f_{fix}[1]"], d[f"f_{fix}[2]"]
    t = None
    tt = folder / "thermal.txt"
    if tt.exists():
        rows = np.loadtxt(tt, ndmin=2)
        t = float(rows[-1, 0])
    fg, ax = plt.subplots(1, 2, figsize=(12, 5))
    o = np.argsort(T)[::-1]    # cold particles on top
    sc = ax[0].scatter(d["x"][o] * 1e3, d["z"][o] * 1e3, c=T[o], s=6, cmap="inferno")
    fg.colorbar(sc, ax=ax[0], label="T")
    o = np.argsort(fs)
    sc = ax[1].scatter(d["x"][o] * 1e3, d["z"][o] * 1e3, c=fs[o], s=6, cmap="viridis",
                       vmin=0, vmax=max(0.5, fs.max()))
    fg.colorbar(sc, ax=ax[1], label="solid fraction")
    for a_ in ax:
        a_.set_aspect("equal"); a_.set_xlabel("x (mm)"); a_.set_ylabel("z (mm)")
        a_.set_xlim(d["box"][0] * 1e3); a_.set_ylim(d["box"][2] * 1e3)
    title = f"step {step:.0f}" + (f", t = {t:.3f} s" if t is not None else "")
    ax[0].set_title(f"plate, temperature ({title})"); ax[1].set_title("solid fraction")
    fg.text(0.01, 0.01, f"sphcast thermal-check --plate {folder.name}", fontsize=7)
    fg.tight_layout(); fg.savefig(png, dpi=120); plt.close(fg)
    return {"step": step, "time": t, "n": len(T), "T_min": float(T.min()), "T_max": float(T.max()),
            "T_mean": float(T.mean()), "fs_max": float(fs.max()), "n_stopped": int((fs >= 0.5).sum())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="docs")
    ap.add_argument("--plate", default=None, help="only plot the last metal dump of this plate "
                    "output folder (in.plate -var thermal yes) to figures/thermal_plate.png")
    a = ap.parse_args(argv)
    out = Path(a.out)
    fig = out / "figures"
    fig.mkdir(parents=True, exist_ok=True)
    if a.plate:
        print(json.dumps(plot_plate(Path(a.plate), fig / "thermal_plate.png"), indent=1))
        return 0
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0 = time.perf_counter()
    res = {}
    erfs = [erf_case(kernel=kk) for kk in ("cubic", "wendland")]
    st = [stefan_case(kernel=kk) for kk in ("cubic", "wendland")]
    st_mush = stefan_case(kernel="cubic", mush=2.0)
    nw = newton_case()
    res["erf"] = {e["kernel"]: {"times": e["times"], "err": e["err"]} for e in erfs}
    res["stefan"] = {s["kernel"]: {"lambda": s["lambda"], "times": s["times"], "X": s["X"],
                                   "X_exact": s["X_exact"], "err": s["err"]} for s in st}
    res["stefan_mush2K"] = {"times": st_mush["times"], "err": st_mush["err"]}
    res["newton"] = {k: nw[k] for k in ("biot", "q1", "q_exact", "q_err", "max_err", "energy")}
    res["wall_s"] = time.perf_counter() - t0
    res["command"] = "sphcast thermal-check"
    (out / "thermal.json").write_text(json.dumps(res, indent=1))

    fg, ax = plt.subplots(1, 2, figsize=(11, 4))
    for e, ls in zip(erfs, ("-", "--")):
        for (xs, T, ex), t in zip(e["profiles"], e["times"]):
            xs = np.array(xs) * 1e3
            ax[0].plot(xs, T, "o" if ls == "-" else "x", ms=3, label=f"SPH {e['kernel']} t={t:.0f} s")
            if ls == "-":
                ax[0].plot(xs, ex, "k-", lw=0.8)
        ax[1].plot(e["times"], np.array(e["err"]) * 100, "o" + ls, label=e["kernel"])
    ax[0].set_xlim(30, 90)
    ax[0].set_xlabel("x (mm)"); ax[0].set_ylabel("T"); ax[0].legend(fontsize=7)
    ax[0].set_title("1D conduction: SPH (markers) vs erf (lines)")
    ax[1].axhline(2.0, color="r", lw=0.8); ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("max |T - T_erf| / dT (%)"); ax[1].legend()
    fg.text(0.01, 0.01, res["command"], fontsize=7)
    fg.tight_layout(); fg.savefig(fig / "thermal_erf.png", dpi=120); plt.close(fg)

    fg, ax = plt.subplots(1, 2, figsize=(11, 4))
    s = st[0]
    for (xs, T, fs), t in zip(s["profiles"], s["times"]):
        xs = np.array(xs)
        ax[0].plot(xs * 1e3, T, "o", ms=3, label=f"SPH t={t:.0f} s")
        ax[0].plot(xs * 1e3, stefan_exact_T(xs, t, s["lambda"]), "k-", lw=0.8)
    ax[0].set_xlabel("x (mm)"); ax[0].set_ylabel("T"); ax[0].legend(fontsize=7)
    ax[0].set_title("Stefan: T, SPH (markers) vs Neumann (lines)")
    tt = np.linspace(0, max(s["times"]), 100)
    ax[1].plot(tt, 2 * s["lambda"] * np.sqrt(ALPHA * tt) * 1e3, "k-", label="Neumann")
    for r, mk in zip(st + [st_mush], ("o", "x", "s")):
        lab = r["kernel"] + (" (mush 2 K)" if r is st_mush else "")
        ax[1].plot(r["times"], np.array(r["X"]) * 1e3, mk, label=f"SPH {lab}")
    ax[1].set_xlabel("t (s)"); ax[1].set_ylabel("solid thickness X (mm)"); ax[1].legend()
    fg.text(0.01, 0.01, res["command"], fontsize=7)
    fg.tight_layout(); fg.savefig(fig / "thermal_stefan.png", dpi=120); plt.close(fg)

    fg, ax = plt.subplots(figsize=(5.5, 4))
    tt = np.linspace(0, max(nw["times"]), 100)
    tau = RHO * CP * 6 * DX / nw["htc"]
    ax.plot(tt, 100 * np.exp(-tt / tau), "k-", label="Newton: exp(-htc t/(rho cp L))")
    ax.plot(nw["times"], nw["T"], "o", label="SPH mean T")
    ax.set_xlabel("t (s)"); ax.set_ylabel("T - Tw"); ax.legend()
    ax.set_title(f"Slab cooling into the wall, Bi = {nw['biot']:.3g}")
    fg.text(0.01, 0.01, res["command"], fontsize=7)
    fg.tight_layout(); fg.savefig(fig / "thermal_newton.png", dpi=120); plt.close(fg)

    print(json.dumps({k: v for k, v in res.items()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
