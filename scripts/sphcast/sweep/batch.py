"""``sphcast batch SWEEP.toml``: parameter sweeps over decks, one LAMMPS per case.

A sweep file (TOML) names decks and grids of their index variables; every combination is a
case. Each case runs in its own worker process (``sphcast batch --worker DIR``,
under ``mpirun -np N`` with ``--np N``), through the ``lammps`` module, in its own folder
``OUT/cases/<deck>-<hash>``, and leaves there its LAMMPS log and ``metrics.json`` (both
written to a temporary name and renamed into place, metrics last). A case is finished when
its ``metrics.json`` exists: a rerun skips it and redoes every other case from scratch.
``OUT/summary.csv`` has one row per case. See docs/batch.md.

    sphcast batch SWEEP.toml [--out DIR] [--jobs N] [--np N] [--timeout S] [--retry-errors]
                             [--list] [--quiet]
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import os
import re
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..io import write_atomic
from . import metrics

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

SWEEP_KEYS = ("name", "description", "vars", "grid", "group")
GROUP_KEYS = ("deck", "label", "vars", "grid", "metric")
PROG = "sphcast batch"


class SweepError(Exception):
    """A mistake in the sweep file or the command line: one line, naming the offending word."""


# ----------------------------------------------------------------------------------------
# the sweep file

@dataclass
class Case:
    deck: str                 # as written in the sweep file, normalised (the case's identity)
    deck_path: str            # path of the deck (absolute in memory; case.json stores it
                              # relative to the case folder, so a results folder moves)
    vars: dict[str, str]      # -var NAME VALUE, all values as LAMMPS sees them
    group: str = ""
    metric: str = "none"
    slug: str = field(init=False)

    def __post_init__(self):
        key = json.dumps([self.deck, sorted(self.vars.items())], separators=(",", ":"))
        stem = Path(self.deck).name
        stem = stem[3:] if stem.startswith("in.") else stem
        stem = re.sub(r"[^A-Za-z0-9_.+-]", "_", stem) or "deck"
        self.slug = f"{stem}-{hashlib.sha1(key.encode()).hexdigest()[:10]}"

    def spec(self) -> dict:
        return {"case": self.slug, "deck": self.deck, "deck_path": self.deck_path,
                "vars": self.vars, "group": self.group, "metric": self.metric}


def _value(v, where: str) -> str:
    """A TOML scalar as a LAMMPS -var value."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return v
    raise SweepError(f"{where}: value {v!r} must be a string, number or boolean")


def _table(v, where: str) -> dict:
    if not isinstance(v, dict):
        raise SweepError(f"{where} must be a table, got {v!r}")
    return v


def _check_keys(d: dict, allowed, where: str) -> None:
    for k in d:
        if k not in allowed:
            raise SweepError(f"{where}: unknown key '{k}' (expected one of {', '.join(allowed)})")


def resolve_deck(name: str, sweep_dir: Path) -> Path | None:
    """The deck file: as given, relative to the current folder, the sweep file's folder, or
    (for ``inputs/...``) the source tree's or the installed package's inputs."""
    p = Path(name)
    cands = [p] if p.is_absolute() else [Path.cwd() / p, sweep_dir / p]
    for c in cands:
        if c.is_file():
            return c.resolve()
    if not p.is_absolute() and p.parts and p.parts[0] == "inputs":
        from ..io import find_input as find_deck

        try:
            return find_deck("/".join(p.parts[1:])).resolve()
        except FileNotFoundError:
            return None
    return None


def deck_variables(text: str) -> set[str]:
    """Names a deck takes with ``-var``: its index variables, and variables it uses without
    defining them. (``-var`` makes an index variable; a deck's equal-style one cannot be set.)"""
    styles: dict[str, str] = {}
    for m in re.finditer(r"^\s*variable\s+(\S+)\s+(\S+)", text, re.M):
        styles.setdefault(m.group(1), m.group(2))
    used = set(re.findall(r"\$\{(\w+)\}", text)) | set(re.findall(r"\bv_(\w+)", text))
    return {n for n, s in styles.items() if s == "index"} | (used - styles.keys())


def load_sweep(path: str | Path) -> tuple[str, str, list[Case]]:
    """Parse and check a sweep file; returns (name, description, cases)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise SweepError(f"{path}: {e.strerror}")
    try:
        doc = tomllib.loads(raw.decode())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise SweepError(f"{path}: not valid TOML: {e}")
    _check_keys(doc, SWEEP_KEYS, str(path))
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.+-]+", name):
        raise SweepError(f"{path}: name {name!r} must be a word (letters, digits, _ . + -)")
    desc = doc.get("description", "")
    top_vars = _table(doc.get("vars", {}), f"{path}: vars")
    top_grid = _table(doc.get("grid", {}), f"{path}: grid")
    groups = doc.get("group")
    if groups is None:
        raise SweepError(f"{path}: no [[group]] table (each names a deck and its grid)")
    if not isinstance(groups, list) or not all(isinstance(g, dict) for g in groups):
        raise SweepError(f"{path}: group must be an array of tables ([[group]])")
    cases: list[Case] = []
    seen: set[str] = set()
    for i, g in enumerate(groups, 1):
        where = f"{path}: group {i}"
        _check_keys(g, GROUP_KEYS, where)
        if "deck" not in g:
            raise SweepError(f"{where}: missing key 'deck'")
        deck = g["deck"]
        if not isinstance(deck, str):
            raise SweepError(f"{where}: deck must be a path, got {deck!r}")
        deck = os.path.normpath(deck)
        where = f"{path}: group {i} ({deck})"
        dp = resolve_deck(deck, path.parent)
        if dp is None:
            raise SweepError(f"{where}: unknown deck '{deck}' (no such file)")
        label = g.get("label", "")
        if not isinstance(label, str):
            raise SweepError(f"{where}: label must be a string, got {label!r}")
        metric = g.get("metric", metrics.for_deck(Path(deck).name))
        if not isinstance(metric, str) or metrics.get(metric) is None:
            raise SweepError(f"{where}: unknown metric '{metric}' (expected one of "
                             f"{metrics.describe()})")
        gv = _table(g.get("vars", {}), f"{where}: vars")
        gg = _table(g.get("grid", {}), f"{where}: grid")
        for k in gv:
            if k in gg:
                raise SweepError(f"{where}: '{k}' is in both vars and grid")
        for k in top_vars:
            if k in top_grid:
                raise SweepError(f"{path}: '{k}' is in both vars and grid")
        # the group's keys override the top-level ones
        fixed = {k: v for k, v in top_vars.items() if k not in gg}
        fixed.update(gv)
        grid = {k: v for k, v in top_grid.items() if k not in gv}
        grid.update(gg)
        allowed = deck_variables(dp.read_text())
        for k in list(fixed) + list(grid):
            if k not in allowed:
                raise SweepError(f"{where}: unknown variable '{k}' (the deck's index variables: "
                                 f"{', '.join(sorted(allowed))})")
        fixed_s = {k: _value(v, f"{where}: vars {k}") for k, v in fixed.items()}
        axes = []
        for k, vals in grid.items():
            if not isinstance(vals, list):
                raise SweepError(f"{where}: grid '{k}' must be a list, got {vals!r}")
            if not vals:
                raise SweepError(f"{where}: grid '{k}' is an empty list")
            axes.append([(k, _value(v, f"{where}: grid {k}")) for v in vals])
        for combo in itertools.product(*axes):
            c = Case(deck, str(dp), {**fixed_s, **dict(combo)}, label, metric)
            if c.slug not in seen:
                seen.add(c.slug)
                cases.append(c)
    return name, desc, cases


def final_thermo(lmp, header: list[str]) -> dict:
    """The thermo keywords of the deck's last ``thermo_style`` (``header``, as the log prints
    them), evaluated now: fix halt stops a run without a last thermo line. Keywords that
    cannot be evaluated from the library are left out (the log's last row has them)."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR

    out = {}
    for kw in header:
        m = re.fullmatch(r"([cfv])_([^\[\]]+)(?:\[(\d+)\])?", kw)
        try:
            if m is None:
                try:
                    val = lmp.get_thermo(kw.lower())
                except Exception:
                    val = lmp.get_thermo(kw.lower().replace("_", ""))
            elif m.group(1) == "v" and m.group(3) is None:
                val = lmp.extract_variable(m.group(2))
            elif m.group(1) == "c":
                if m.group(3) is None:
                    val = lmp.extract_compute(m.group(2), LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
                else:
                    val = lmp.extract_compute(m.group(2), LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
                    val = val[int(m.group(3)) - 1]
            elif m.group(1) == "f":
                if m.group(3) is None:
                    val = lmp.extract_fix(m.group(2), LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
                else:
                    val = lmp.extract_fix(m.group(2), LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR,
                                          int(m.group(3)) - 1)
            else:
                continue
        except Exception:
            continue
        if isinstance(val, (int, float)):
            out[kw] = float(val)
    return out


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def log_stats(text: str) -> dict:
    """Run statistics from a LAMMPS log: loop time, steps, Pair time, neighbour count, and
    the last thermo row (as ``thermo``), summed over the runs where it adds up."""
    out: dict = {}
    loops = re.findall(rf"^Loop time of ({_NUM}) on (\d+) procs for (\d+) steps with (\d+) atoms",
                       text, re.M)
    if loops:
        out["loop_s"] = sum(float(l[0]) for l in loops)
        out["run_steps"] = sum(int(l[2]) for l in loops)
        out["procs"] = int(loops[-1][1])
    pair = re.findall(rf"^Pair\s*\|\s*({_NUM})\s*\|\s*({_NUM})", text, re.M)
    if pair:
        out["pair_s"] = sum(float(p[1]) for p in pair)       # average over ranks
    neigh = re.findall(r"^Total # of neighbors = (\d+)", text, re.M)
    if neigh:
        out["neighbors"] = int(neigh[-1])
    header, row = None, None
    for line in text.splitlines():
        w = line.split()
        if w and w[0] == "Step":
            header = w
        elif header and len(w) == len(header):
            try:
                row = [float(s) for s in w]
            except ValueError:
                continue
            out["thermo"] = dict(zip(header, row))
    return out


# ----------------------------------------------------------------------------------------
# the worker: one case, in its own folder

def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    except (OSError, IndexError):
        return True
    return state not in ("Z", "X")


def _watch_parent(pid: int) -> None:
    """A worker ends itself when the batch that started it is gone (killed with -9, say):
    the case stays unfinished and the next run redoes it, instead of a stray worker
    finishing it while the rerun does it again."""
    while True:
        time.sleep(0.25)
        if not _alive(pid):
            os._exit(3)


def _thermo_header(log: Path) -> list[str] | None:
    """The column names of the last thermo header line in a (partial) LAMMPS log."""
    header = None
    try:
        with open(log, errors="replace") as f:
            for line in f:
                w = line.split()
                if w and w[0] == "Step":
                    header = w
    except OSError:
        pass
    return header


def _machine() -> str:
    import platform

    cpu = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.machine()}, {os.cpu_count()} cores" + (f", {cpu}" if cpu else "")


def _rank() -> int:
    for k in ("PMI_RANK", "PMIX_RANK", "OMPI_COMM_WORLD_RANK"):
        if k in os.environ:
            return int(os.environ[k])
    return 0


def run_worker(case_dir: str | Path) -> int:
    """Run the case described in ``case_dir/case.json``; rank 0 writes log.lammps and then
    metrics.json. A LAMMPS (or scoring) error is a finished case with status "error"."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the batch decides when a worker stops
    parent = os.environ.get("SPHCAST_BATCH_PARENT")
    if parent:
        threading.Thread(target=_watch_parent, args=(int(parent),), daemon=True).start()
    case_dir = Path(case_dir).resolve()
    os.chdir(case_dir)
    spec = json.loads((case_dir / "case.json").read_text())
    # the launcher's word for the rank until LAMMPS is up; then MPI's own (world_rank)
    rank0 = _rank() == 0
    print(f"sphcast batch worker: pid {os.getpid()}, launcher rank {_rank()}", flush=True)
    attempt = 1
    af = case_dir / "attempts"
    if rank0:
        attempt = (int(af.read_text()) if af.exists() else 0) + 1
        write_atomic(af, f"{attempt}\n")
    metric = metrics.get(spec["metric"])
    if metric is None:
        raise SystemExit(f"sphcast batch worker: unknown metric {spec['metric']!r}")
    part = case_dir / ".log.lammps.part"
    args = ["-screen", "none", "-log", str(part), "-nocite"]
    for k, v in spec["vars"].items():
        args += ["-var", k, v]
    if metric.deck_args is not None:
        args += metric.deck_args(case_dir)
    m: dict = {"case": spec["case"], "deck": spec["deck"], "group": spec["group"],
               "vars": spec["vars"], "metric": spec["metric"], "status": "ok", "message": "",
               "attempt": attempt, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
               "machine": _machine()}
    t_start = time.perf_counter()
    wall = float("nan")
    lmp = None
    try:
        from .. import lammps as make_lammps

        lmp = make_lammps(args)
        me, nprocs = lmp.extract_setting("world_rank"), lmp.extract_setting("world_size")
        if (me == 0) != rank0:
            print(f"sphcast batch worker: launcher rank {_rank()} is MPI rank {me} of "
                  f"{nprocs}", flush=True)
            rank0 = me == 0
            if rank0:
                attempt = (int(af.read_text()) if af.exists() else 0) + 1
                write_atomic(af, f"{attempt}\n")
                m["attempt"] = attempt
        t0 = time.perf_counter()
        lmp.file(str((case_dir / spec["deck_path"]).resolve()))
        if metric.after is not None:
            metric.after(lmp)
        wall = time.perf_counter() - t0
        m.update(metric.score(lmp, rank0))
        try:
            header = list(lmp.last_thermo() or {})
        except Exception:
            header = _thermo_header(part)
        if header:
            m["thermo"] = final_thermo(lmp, header)
    except Exception as e:  # LAMMPS errors arrive as Exception("ERROR: ...\nLast input line: ...")
        wall = time.perf_counter() - t0 if lmp is not None else wall
        lines = str(e).strip().splitlines() or [type(e).__name__]
        first = lines[0]
        if not first.startswith("ERROR"):
            first = f"{type(e).__name__}: {first}"
        m["status"] = "error"
        m["message"] = first.removeprefix("ERROR: ")
        m["message_detail"] = "\n".join(lines[1:])
        if metric.verdict_on_error:
            # a run that fails is a verdict too (the stability suite's "run failed", say)
            try:
                m.update(metric.score(lmp, rank0, finished=False))
            except Exception as e2:
                m["message_detail"] += f"\nscoring the diagnostics failed: {e2}"
    if lmp is not None:
        for key, fn in (("steps", lambda: int(lmp.get_thermo("step"))),
                        ("particles", lambda: int(lmp.get_natoms()))):
            try:
                m[key] = fn()
            except Exception:
                pass
        lmp.close()
    if not rank0:
        return 0
    m["wall_s"] = wall
    m["wall_total_s"] = time.perf_counter() - t_start
    m["ref_error_kind"] = metric.doc
    if part.exists():
        text = part.read_text(errors="replace")
        os.replace(part, case_dir / "log.lammps")
        st = log_stats(text)
        # the last printed thermo row fills in what the library could not evaluate
        st["thermo"] = {**st.get("thermo", {}), **m.get("thermo", {})}
        m.update(st)
        if st.get("pair_s") and st.get("neighbors") and st.get("run_steps"):
            # core-ns per neighbour-list entry (pairs within cutoff + skin)
            m["ns_per_pair"] = st["pair_s"] * st["procs"] / (st["run_steps"] * st["neighbors"]) * 1e9
        if st.get("loop_s") and st.get("run_steps") and m.get("particles"):
            m["ns_per_particle_step"] = (st["loop_s"] * st["procs"]
                                         / (st["run_steps"] * m["particles"]) * 1e9)
    m["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    write_atomic(case_dir / "metrics.json", json.dumps(_clean(m), indent=1) + "\n")
    return 0


def _clean(v):
    """JSON without NaN/inf (null instead) and with numpy scalars as Python numbers."""
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


# ----------------------------------------------------------------------------------------
# the runner

class Progress:
    """The sweep's progress on stderr: a tqdm bar (drawn on a terminal only) and a line per
    finished case either way ("[ 3/28] ok  SLUG  VARS")."""

    def __init__(self, total: int, done: int, quiet: bool = False, stream=None):
        from tqdm import tqdm

        self.total, self.done, self.quiet = total, done, quiet
        self.stream = stream or sys.stderr
        tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.n_ok = self.n_err = 0
        self.running = 0
        self.t0 = time.monotonic()
        self.bar = tqdm(total=total, initial=done, file=self.stream, unit="case",
                        disable=quiet or not tty, dynamic_ncols=True, leave=False)

    def _counts(self) -> str:
        return f"ok {self.n_ok} failed {self.n_err} running {self.running}"

    def draw(self) -> None:
        self.bar.n = self.done
        self.bar.set_postfix_str(self._counts(), refresh=True)

    def event(self, msg: str) -> None:
        if self.quiet:
            return
        w = len(str(self.total))
        self.bar.write(f"[{self.done:{w}d}/{self.total}] {msg}", file=self.stream)
        self.draw()

    def close(self) -> None:
        self.bar.close()
        if not self.quiet:
            el = int(time.monotonic() - self.t0)
            self.stream.write(f"{self.done}/{self.total} cases, {self._counts()}, "
                              f"{el // 60}:{el % 60:02d}\n")
            self.stream.flush()


def _mpirun() -> str:
    from .. import mpirun

    try:
        return mpirun()
    except FileNotFoundError as e:
        raise SweepError(f"--np: {e}") from None


def _short_vars(c: Case, varying: set[str]) -> str:
    return " ".join(f"{k}={v}" for k, v in c.vars.items() if k in varying)


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def summary_csv(cases: list[Case], metrics: dict[str, dict]) -> str:
    """One row per case (in sweep order): identity, status, the variables (``var:NAME``),
    error and cost, every other scalar metric, the last thermo row (``thermo:NAME``)."""
    var_names: list[str] = []
    for c in cases:
        for k in c.vars:
            if k not in var_names:
                var_names.append(k)
    first = ["case", "group", "deck", "status"]
    cost = ["ref_error", "wall_s", "steps", "particles", "ns_per_pair", "ns_per_particle_step",
            "procs"]
    skip = set(first) | set(cost) | {"vars", "message", "message_detail", "thermo", "metric",
                                     "ref_error_kind", "started", "finished"}
    extra: list[str] = []
    thermo: list[str] = []
    for c in cases:
        m = metrics.get(c.slug, {})
        for k, v in m.items():
            if k not in skip and k not in extra and (v is None or isinstance(v, (int, float, str))):
                extra.append(k)
        for k in (m.get("thermo") or {}):
            if k not in thermo:
                thermo.append(k)
    cols = first + [f"var:{k}" for k in var_names] + cost + sorted(extra) + [f"thermo:{k}" for k in thermo] + ["message"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for c in cases:
        m = metrics.get(c.slug, {})
        row = {"case": c.slug, "group": c.group, "deck": c.deck,
               "status": m.get("status", "pending"), "message": m.get("message", "")}
        row.update({f"var:{k}": v for k, v in c.vars.items()})
        for k in cost + extra:
            if k in m:
                row[k] = m[k]
        for k, v in (m.get("thermo") or {}).items():
            row[f"thermo:{k}"] = v
        w.writerow([_fmt(row.get(k)) for k in cols])
    return buf.getvalue()


def _prepare(case_dir: Path, c: Case) -> None:
    """A fresh case folder (an interrupted attempt's files go; the attempt count stays)."""
    if case_dir.exists():
        for p in case_dir.iterdir():
            if p.name == "attempts" or p.name.startswith("worker.out."):
                continue
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
    case_dir.mkdir(parents=True, exist_ok=True)
    spec = c.spec()
    spec["deck_path"] = os.path.relpath(c.deck_path, case_dir.resolve())
    write_atomic(case_dir / "case.json", json.dumps(spec, indent=1) + "\n")


def _tail(path: Path, n: int = 20) -> list[str]:
    try:
        return path.read_text(errors="replace").splitlines()[-n:]
    except OSError:
        return []


def run_sweep(sweep: str, out: str | None = None, jobs: int | None = None, np_: int = 1,
              timeout: float | None = None, retry_errors: bool = False, quiet: bool = False,
              list_only: bool = False, engine: str = "local",
              engine_opts: list[str] | None = None) -> int:
    name, desc, cases = load_sweep(sweep)
    if np_ < 1:
        raise SweepError(f"--np {np_}: must be at least 1")
    if jobs is not None and jobs < 1:
        raise SweepError(f"--jobs {jobs}: must be at least 1")
    varying = {k for k in {k for c in cases for k in c.vars}
               if len({c.vars.get(k) for c in cases}) > 1}
    from .engines import EngineError, make_engine

    if list_only:
        for c in cases:
            print(f"{c.slug}  {c.deck}  " + " ".join(f"{k}={v}" for k, v in c.vars.items()))
        return 0
    if jobs is None and engine != "slurm":
        try:
            cores = len(os.sched_getaffinity(0))
        except AttributeError:
            cores = os.cpu_count() or 1
        jobs = max(1, cores // np_)
    launcher = [_mpirun(), "-np", str(np_)] if np_ > 1 else []
    outdir = (Path(out) if out else Path("results") / name).absolute()
    try:
        runner = make_engine(engine, outdir, np_, timeout, engine_opts)
    except EngineError as e:
        raise SweepError(str(e)) from None
    cdir = outdir / "cases"
    cdir.mkdir(parents=True, exist_ok=True)
    write_atomic(outdir / "sweep.toml", Path(sweep).read_text())

    metrics: dict[str, dict] = {}
    todo: list[Case] = []
    for c in cases:
        mf = cdir / c.slug / "metrics.json"
        if mf.exists():
            try:
                m = json.loads(mf.read_text())
            except (OSError, json.JSONDecodeError):
                m = None
            if m is not None and not (retry_errors and m.get("status") != "ok"):
                metrics[c.slug] = m
                continue
            if m is not None:
                mf.unlink()
        todo.append(c)
    if jobs is None:    # slurm: every case queued at once, the cluster schedules them
        jobs = max(1, len(todo))

    def write_summary():
        write_atomic(outdir / "summary.csv", summary_csv(cases, metrics))

    prog = Progress(len(cases), len(cases) - len(todo), quiet)
    prog.n_ok = sum(1 for m in metrics.values() if m.get("status") == "ok")
    prog.n_err = len(metrics) - prog.n_ok
    if not quiet:
        print(f"{PROG}: {name}: {len(cases)} cases, {len(cases) - len(todo)} already finished "
              f"in {outdir}; {len(todo)} to run, {min(jobs, max(len(todo), 1))} at a time"
              + (f" on {np_} MPI ranks each" if np_ > 1 else "")
              + (f", engine {engine}" if engine != "local" else ""), file=sys.stderr)
    write_summary()

    import sphcast

    env = dict(os.environ)
    pkg_parent = str(Path(sphcast.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(x for x in (pkg_parent, env.get("PYTHONPATH")) if x)
    env["SPHCAST_BATCH_PARENT"] = str(os.getpid())
    env.setdefault("OMP_NUM_THREADS", "1")
    if np_ > 1:
        env = sphcast.lmp_env(env)

    running: dict[str, tuple[object, Case, float]] = {}
    queue = list(todo)
    relaunched: set[str] = set()

    def finish(c: Case, p, status_if_missing: str, why: str) -> None:
        d = cdir / c.slug
        mf = d / "metrics.json"
        if mf.exists():
            m = json.loads(mf.read_text())
        else:   # the worker died without scoring the case: record why
            tail = _tail(d / "worker.out")
            errl = [l for l in tail if "ERROR" in l] or [l for l in tail[-1:] if l.strip()]
            msg = f"{errl[-1].strip()} ({why})" if errl else why
            m = {"case": c.slug, "deck": c.deck, "group": c.group, "vars": c.vars,
                 "metric": c.metric, "status": status_if_missing,
                 "message": msg.removeprefix("ERROR: "), "message_detail": "\n".join(tail),
                 "returncode": p.returncode,
                 "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
            lp = d / ".log.lammps.part"
            if lp.exists():
                os.replace(lp, d / "log.lammps")
            write_atomic(mf, json.dumps(_clean(m), indent=1) + "\n")
        metrics[c.slug] = m
        prog.done += 1
        if m.get("status") == "ok":
            prog.n_ok += 1
            e = m.get("ref_error")
            extra = f"  error {e:.4g}" if isinstance(e, (int, float)) else ""
            wall = m.get("wall_s")
            wall = f"  {wall:.3g} s" if isinstance(wall, (int, float)) else ""
            prog.event(f"ok     {c.slug}  {_short_vars(c, varying)}{wall}{extra}")
        else:
            prog.n_err += 1
            prog.event(f"{m.get('status', 'error'):6s} {c.slug}  {_short_vars(c, varying)}: "
                       f"{m.get('message', '')}")
        write_summary()

    def on_term(signum, frame):
        raise KeyboardInterrupt

    old_term = signal.signal(signal.SIGTERM, on_term)
    try:
        while queue or running:
            while queue and len(running) < jobs:
                c = queue.pop(0)
                d = cdir / c.slug
                _prepare(d, c)
                cmd = launcher + [sys.executable, "-m", "sphcast.sweep.batch", "--worker", str(d)]
                running[c.slug] = (runner.start(cmd, d, env, d / "worker.out"), c,
                                   time.monotonic())
            prog.running = len(running)
            prog.draw()
            time.sleep(0.05)
            for slug, (p, c, t0) in list(running.items()):
                rc = p.poll()
                if rc is None and timeout and time.monotonic() - t0 > timeout:
                    p.kill()
                    del running[slug]
                    prog.running = len(running)
                    finish(c, p, "timeout", f"killed after the --timeout of {timeout:g} s")
                elif rc is not None:
                    del running[slug]
                    prog.running = len(running)
                    if (rc == 0 and slug not in relaunched
                            and not (cdir / slug / "metrics.json").exists()):
                        # a clean exit that scored nothing (once seen under mpirun in CI,
                        # with an empty worker.out): launch it once more before calling it
                        # an error; worker.out of the first try is kept beside it
                        relaunched.add(slug)
                        wo = cdir / slug / "worker.out"
                        if wo.exists():
                            os.replace(wo, cdir / slug / "worker.out.1")
                        queue.insert(0, c)
                        prog.event(f"again  {slug}: worker exited with code 0 without "
                                   "metrics; relaunched once")
                        continue
                    finish(c, p, "error", f"worker exited with code {rc} without metrics")
    except KeyboardInterrupt:
        for p, c, t0 in running.values():
            p.kill()
        prog.close()
        print(f"{PROG}: interrupted; {len(running)} running case(s) will be redone on rerun",
              file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
    prog.running = 0
    prog.close()
    write_summary()
    bad = [s for s, m in metrics.items() if m.get("status") != "ok"]
    if not quiet:
        print(f"{PROG}: {len(cases) - len(bad)} ok, {len(bad)} failed; summary "
              f"{outdir / 'summary.csv'}", file=sys.stderr)
    return 1 if bad else 0


# ----------------------------------------------------------------------------------------
# command line

def _arguments(p) -> None:
    p.add_argument("sweep", help="sweep file (TOML), e.g. inputs/sweeps/smoke.toml")
    p.add_argument("--out", default=None, help="results folder (default results/<sweep name>)")
    p.add_argument("--jobs", "-j", type=int, default=None,
                   help="cases at once (default: cores / --np)")
    p.add_argument("--np", type=int, default=1, dest="np_", help="MPI ranks per case (mpirun)")
    p.add_argument("--timeout", type=float, default=None, help="seconds per case (default none)")
    p.add_argument("--retry-errors", action="store_true",
                   help="rerun cases that finished with an error or timeout")
    p.add_argument("--list", action="store_true", dest="list_only",
                   help="print the cases (folder name, deck, variables) and stop")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress output")
    p.add_argument("--engine", default="local",
                   help="where the cases run: local (a pool of processes here, the default), "
                        "slurm (a Slurm job per case, through submitit), submitit-local "
                        "(submitit's local executor: the engine path without a cluster)")
    p.add_argument("--engine-opt", action="append", default=[], metavar="KEY=VALUE",
                   dest="engine_opts",
                   help="with --engine slurm: a submitit Slurm parameter without its slurm_ "
                        "prefix (partition=short, time=60, account=...); repeatable")


def add_parser(sub) -> None:
    p = sub.add_parser("batch", help="run a parameter sweep (SWEEP.toml)",
                       description="Run every case of a sweep file; see docs/batch.md.")
    _arguments(p)


def main(args) -> int:
    try:
        return run_sweep(args.sweep, out=args.out, jobs=args.jobs, np_=args.np_,
                         timeout=args.timeout, retry_errors=args.retry_errors,
                         quiet=args.quiet, list_only=args.list_only, engine=args.engine,
                         engine_opts=args.engine_opts)
    except SweepError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        sys.exit(run_worker(sys.argv[2]))
    import argparse

    ap = argparse.ArgumentParser(prog="sphcast batch", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    _arguments(ap)
    sys.exit(main(ap.parse_args()))
