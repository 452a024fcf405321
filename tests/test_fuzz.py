"""Property-based tests (hypothesis): random argument lists for pair_style/pair_coeff sphcast,
fix sphcast/integrate, fix sphcast/wall and fix sphcast/inlet give a clean outcome.

Each argument list is judged by a small model of the command's documented grammar
(docs/*.md): a list the model calls valid must be accepted (and a few steps then run, or
stop with a LAMMPS error); one it calls invalid must raise a LAMMPS error that names the
command, at the command or at the run. Never a crash, a hang, or an invalid value accepted.

The attempts run in a child process (one fresh LAMMPS instance each), so a segfault or an
abort is reported with the attempt that caused it instead of killing pytest; an attempt that
takes longer than HANG_S counts as a hang.
"""

from __future__ import annotations

import json
import math
import os
import re
import selectors
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

HERE = Path(__file__).resolve().parent
HANG_S = 30.0
FUZZ = settings(max_examples=300, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

# ------------------------------------------------------------------ setups (known good)
DX = 0.001
PBOX = [  # 2D periodic block, one type: pair_style, pair_coeff and fix sphcast/integrate
    "units si", "dimension 2", "atom_style sph", "boundary p p p", "atom_modify map array",
    "region box block 0 0.006 0 0.006 -0.0005 0.0005 units box", "create_box 1 box",
    f"lattice sq {DX} origin 0.5 0.5 0", "create_atoms 1 box", "mass * 1.0e-3",
    "set group all sph/rho 1000.0", "displace_atoms all random 0.0001 0.0001 0 77 units box",
    "velocity all set 0.01 0.0 0.0", f"neighbor {0.3 * DX} bin",
    "neigh_modify every 1 delay 0 check yes", "timestep 1e-5",
]
PAIR = "pair_style sphcast kernel cubic"
COEFF = "pair_coeff * * 1000 10 1e-3 0.0012"
INTEGRATE = "fix int all sphcast/integrate dt/cfl 0.25"
RUN = ["run 3"]

TANK = [  # 2D tank: fluid (type 1) in a U of 3 wall layers (type 2), normals auto or nrm
    "units si", "dimension 2", "atom_style sph", "boundary f f p", "atom_modify map array",
    "region box block -0.003 0.009 -0.003 0.008 -0.0005 0.0005 units box", "create_box 2 box",
    f"lattice sq {DX} origin 0.5 0.5 0",
    "region water block 0 0.006 0 0.004 INF INF units box",
    "region inside block 0 0.006 0 INF INF INF units box",
    "region walls intersect 2 box inside side out",
    "create_atoms 1 region water", "create_atoms 2 region walls",
    "group fluid type 1", "group wall type 2", "group empty empty", "mass * 1.0e-3",
    "set group all sph/rho 1000.0", "pair_style sphcast kernel cubic", COEFF,
    f"neighbor {0.3 * DX} bin", "neigh_modify every 1 delay 0 check yes exclude group wall wall",
    "fix grav fluid gravity 9.81 vector 0 -1 0", "fix int fluid sphcast/integrate dt/cfl 0.25",
    "timestep 1e-5",
    "fix nrm all property/atom d2_nrm 3", "set group wall d2_nrm[2] 1.0",
    "fix zero all property/atom d2_zero 3",
]

INLET_BOX = (-0.006, 0.006, -0.006, 0.006, -0.04, 0.002)
H3 = 1.3 * DX
INLET = [  # tests/test_inlet.py SETUP: 3D box, pair sphcast, fix sphcast/integrate on metal
    "units si", "dimension 3", "atom_style sph", "boundary f f f", "atom_modify map array",
    "region box block {} {} {} {} {} {}".format(*INLET_BOX), "create_box 1 box",
    f"mass 1 {1000.0 * DX**3!r}", "pair_style sphcast kernel wendland viscosity none",
    f"pair_coeff 1 1 1000.0 10.0 0.0 {H3!r}", f"neighbor {0.3 * DX!r} bin",
    "neigh_modify every 1 delay 0 check yes", f"timestep {0.25 * H3 / 10.0!r}",
    "group metal type 1", "fix int metal sphcast/integrate",
]

# ------------------------------------------------------------------ the child process


SEGFAULT = "# segfault (test of the harness)"


def _attempt(l, req) -> dict:
    """Run setup (must pass), then the judged commands, then the run, in one instance."""
    import numpy as np

    stage = "setup"
    try:
        for c in req["setup"]:
            if c == SEGFAULT:    # the harness' own test: die as a crashing style would
                os.kill(os.getpid(), signal.SIGSEGV)
            l.command(c)
        stage = "command"
        for c in req["commands"]:
            l.command(c)
        stage = "run"
        for c in req["run"]:
            l.command(c)
    except Exception as e:    # a LAMMPS ERROR, raised as an exception by the library
        return {"stage": stage, "msg": str(e).strip()}
    n = l.get_natoms()
    finite = all(bool(np.isfinite(np.array(l.gather_atoms(name, 1, k))).all())
                 for name, k in (("x", 3), ("v", 3), ("rho", 1))) if n else True
    return {"stage": "ok", "natoms": n, "finite": finite}


def _worker() -> None:
    """Child: one JSON request per line on stdin, one '@@' reply line per request on stdout."""
    sys.path.insert(0, str(HERE))
    from conftest import lmp

    for line in sys.stdin:
        req = json.loads(line)
        l = lmp()
        try:
            rep = _attempt(l, req)
        finally:
            l.close()
        sys.stdout.write("@@" + json.dumps(rep) + "\n")
        sys.stdout.flush()


class Crash(Exception):
    pass


class Worker:
    """The parent's handle on the child; restarted after a crash or a hang."""

    def __init__(self):
        self.proc = None
        self.err = None

    def start(self):
        self.err = tempfile.TemporaryFile(mode="w+")
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.err, text=True,
                                     bufsize=1, cwd=tempfile.gettempdir(), env=dict(os.environ))
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)

    def stop(self):
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            self.proc = None

    def stderr_tail(self) -> str:
        self.err.seek(0)
        return self.err.read()[-2000:]

    def ask(self, req: dict) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        end = time.monotonic() + HANG_S
        while True:
            left = end - time.monotonic()
            if left <= 0 or not self.sel.select(timeout=left):
                self.stop()
                raise Crash(f"hang: no answer within {HANG_S} s")
            line = self.proc.stdout.readline()
            if not line:    # EOF: the child died
                rc = self.proc.wait()
                tail = self.stderr_tail()
                self.proc = None
                raise Crash(f"crash: exit status {rc}\n{tail}")
            if line.startswith("@@"):
                return json.loads(line[2:])


WORKER = Worker()


@pytest.fixture(scope="module", autouse=True)
def _stop_worker():
    yield
    WORKER.stop()


def judge(setup, commands, verdict, names: str, run=RUN):
    """Run one attempt and check its outcome against the model's verdict.

    verdict: True (valid: accepted, then a clean run or a LAMMPS error), False (invalid: a
    LAMMPS error naming the command, at the command or at the run), None (either).
    names: regex (case-insensitive) an error about the judged command must match."""
    try:
        rep = WORKER.ask({"setup": setup, "commands": commands, "run": run})
    except Crash as e:
        pytest.fail(f"{commands}: {e}")
    if os.environ.get("SPHCAST_FUZZ_LOG"):    # for a look at what the examples reach
        with open(os.environ["SPHCAST_FUZZ_LOG"], "a") as f:
            f.write(json.dumps({"style": names, "commands": commands, "verdict": verdict, **rep})
                    + "\n")
    where = f"{commands} (model: {'valid' if verdict else 'invalid' if verdict is False else '?'})"
    assert rep["stage"] != "setup", f"setup failed: {rep['msg']}"
    named = rep["stage"] != "ok" and re.search(names, rep["msg"], re.I)
    if rep["stage"] == "command":
        assert named, f"{where}: error does not name the command: {rep['msg']!r}"
        assert verdict is not True, f"{where}: valid input rejected: {rep['msg']!r}"
    elif rep["stage"] == "run":
        if verdict is False:
            assert named, f"{where}: accepted, then a run error not naming it: {rep['msg']!r}"
    else:
        assert verdict is not False, f"{where}: invalid input accepted and run"
    return rep


# ------------------------------------------------------------------ tokens
NUM_RE = re.compile(r"^[+-]?(\d+\.?\d*|\d*\.?\d+)([eE][+-]?\d+)?$")   # utils::is_double
INT_RE = re.compile(r"^[+-]?\d+$")                                      # utils::is_integer


def num(tok: str):
    """The value LAMMPS' parser takes from tok, or None where it is an error (not a number,
    or beyond the range of a double); strtod and float() round alike."""
    if not NUM_RE.match(tok):
        return None
    x = float(tok)
    return x if math.isfinite(x) else None


NUMBERS = ["0", "-0", "0.0", "1", "-1", "2", "7", "0.5", "0.25", "1.5", "1e-3", "-1e-3",
           "0.001", "0.0012", "1000", "10", "40", "2e-3", "2e-5", "1e300", "-1e300", "1e400",
           "-1e400", "1e-400", "1e-310", ".5", "5.", "+3", "1e5", "99999999999"]
NON_NUMBERS = ["nan", "NaN", "inf", "-inf", "Infinity", "0x10", "1,5", "1.2mm", "1e", "--1",
               "e5", "x", "fast", "water", "none", "foo", "1*", "*", "**", "1*99999999999999999999"]


@st.composite
def anything(draw):
    """Any token: from the lists above, or (one time in five) any float, inf and nan too."""
    if draw(st.integers(0, 4)) == 4:
        return repr(draw(st.floats(allow_nan=True)))
    return draw(st.sampled_from(NUMBERS + NON_NUMBERS))


ANY = anything()


@st.composite
def pick(draw, good, odd=()):
    """A token: mostly one of `good`, one time in eight one of `odd` (edge values, valid or
    not), one time in twenty-five any token."""
    r = draw(st.integers(0, 199))    # hypothesis favours small values: 0 is a good token
    if r >= 192:
        return draw(ANY)
    if r >= 167 and odd:
        return draw(st.sampled_from(list(odd)))
    return draw(st.sampled_from(list(good)))


@st.composite
def mixed(draw, grammar, vocab, n=8):
    """Half the time the grammar's list, some of the time that list with one token dropped,
    inserted or duplicated or its tail cut, else a random list of tokens from vocab."""
    r = draw(st.integers(0, 9))
    if r >= 8:
        return draw(st.lists(vocab, max_size=n))
    t = list(draw(grammar))
    if r < 5 or not t:
        return t
    i = draw(st.integers(0, len(t) - 1))
    op = draw(st.sampled_from(["drop", "insert", "dup", "cut"]))
    if op == "drop":
        del t[i]
    elif op == "insert":
        t.insert(i, draw(vocab))
    elif op == "dup":
        t.insert(i, t[i])
    else:
        t = t[:i]
    return t


def flat(items):
    return [w for it in items for w in it]


# ------------------------------------------------------------------ pair_style sphcast
PS_WORDS = ["kernel", "viscosity", "gamma", "pb", "diffusion", "cubic", "wendland", "laminar",
            "none", "molteni", "fourtakas", "artificial", "shifting", "quintic"]
ps_vocab = st.sampled_from(PS_WORDS) | ANY
ps_item = st.one_of(
    st.tuples(st.just("viscosity"), pick(["laminar", "none"], ["artificial"])),
    st.tuples(st.just("viscosity"), st.just("artificial"), pick(["0.1", "1", "0.02"],
                                                                ["0", "2", "1e-310", "-0.1"])),
    st.tuples(st.just("gamma"), pick(["7", "1", "3.5"], ["0.5", "1e300", "-7", "0"])),
    st.tuples(st.just("pb"), pick(["0", "2.0", "1e5"], ["-1", "1e300", "-0"])),
    st.tuples(st.just("diffusion"), pick(["none"], ["molteni", "fourtakas"])),
    st.tuples(st.just("diffusion"), pick(["molteni", "fourtakas"]),
              pick(["0.1", "1", "0.5"], ["0", "2", "1e-310", "-0.1"])),
)
ps_kernel = st.tuples(st.just("kernel"), pick(["cubic", "wendland"]))


@st.composite
def ps_grammar(draw):
    items = [draw(ps_kernel)] + draw(st.lists(ps_item, max_size=3))
    return flat(draw(st.permutations(items)))


pair_style_args = mixed(ps_grammar(), ps_vocab)


def pair_style_valid(t) -> bool:
    if len(t) < 2:
        return False
    i, kernel = 0, False
    while i < len(t):
        k = t[i]
        if k not in ("kernel", "viscosity", "gamma", "pb", "diffusion") or i + 1 >= len(t):
            return False
        v = t[i + 1]
        if k == "kernel":
            if v not in ("cubic", "wendland"):
                return False
            kernel = True
        elif k == "viscosity":
            if v == "artificial":    # artificial ALPHA, 0 < ALPHA <= 1
                if i + 2 >= len(t):
                    return False
                x = num(t[i + 2])
                if x is None or not 0.0 < x <= 1.0:
                    return False
                i += 1
            elif v not in ("laminar", "none"):
                return False
        elif k == "diffusion":
            if v in ("molteni", "fourtakas"):
                if i + 2 >= len(t):
                    return False
                x = num(t[i + 2])
                if x is None or not 0.0 < x <= 1.0:
                    return False
                i += 1
            elif v != "none":
                return False
        else:
            x = num(v)
            if x is None or not (x >= 1.0 if k == "gamma" else x >= 0.0):
                return False
        i += 2
    return kernel


@FUZZ
@given(pair_style_args)
def test_fuzz_pair_style(t):
    judge(PBOX, ["pair_style sphcast " + " ".join(t), COEFF, INTEGRATE],
          pair_style_valid(t), r"pair[ _]style sphcast")


# ------------------------------------------------------------------ pair_coeff (sphcast)
TYPES_OK = ["1", "*", "1*", "*1", "1*1"]
TYPES_BAD = ["2", "0", "-1", "x", "1*2", "*2", "2*", "**", "1.5", "*0", "1*1*1", "99999999999",
             "1*99999999999999999999"]
pc_type = pick(TYPES_OK, TYPES_BAD)
pc_args = mixed(st.tuples(pc_type, pc_type, pick(["1000", "1", "2371.0"], ["0", "-1", "1e300"]),
                          pick(["10", "1", "20"], ["1e200", "3e153", "0", "-10"]),
                          pick(["1e-3", "0", "0.05"], ["-1e-3", "1e300"]),
                          pick(["0.0012", "0.0015"], ["1e-300", "0.1", "0", "-0.0012"]))
                .map(list), ANY | pc_type)


def types_ok(s: str, ntypes: int = 1) -> bool:
    m = re.fullmatch(r"(\d{0,9})(\*?)(\d{0,9})", s)
    if not m or (not m[2] and (not m[1] or m[3])):
        return False
    lo = int(m[1]) if m[1] else 1
    hi = int(m[3]) if m[3] else (ntypes if m[2] else lo)
    return 1 <= lo <= hi <= ntypes


def pair_coeff_valid(t) -> bool:
    if len(t) != 6 or not (types_ok(t[0]) and types_ok(t[1])):
        return False
    rho0, c0, mu, h = (num(w) for w in t[2:])
    if None in (rho0, c0, mu, h) or not (rho0 > 0 and c0 > 0 and mu >= 0 and h > 0):
        return False
    return math.isfinite(rho0 * c0 * c0)    # B = rho0 c0^2 / gamma representable


@FUZZ
@given(pc_args)
def test_fuzz_pair_coeff(t):
    # LAMMPS' own pair_coeff check (fewer than 2 words) says "pair coefficients"
    judge(PBOX, [PAIR, "pair_coeff " + " ".join(t), INTEGRATE], pair_coeff_valid(t),
          r"pair_coeff|pair coefficients")


# ------------------------------------------------------------------ fix sphcast/integrate
INT_KEYS = ["dt/cfl", "dt/force", "dt/visc", "dt/max", "dt/min", "shift"]
int_vocab = st.sampled_from(INT_KEYS + ["xsph", "dt"]) | ANY
INT_VALUES = {"dt/cfl": ["0.25", "0.5", "1"], "dt/force": ["0.25", "1"], "dt/visc": ["0.125"],
              "dt/max": ["1e-4", "1e-5"], "dt/min": ["0", "1e-9", "1e-8"], "shift": ["6", "1"]}
int_item = st.sampled_from(INT_KEYS).flatmap(
    lambda k: st.tuples(st.just(k), pick(INT_VALUES[k], ["0", "-1", "2", "1e300", "1e-310"])))


@st.composite
def int_grammar(draw):
    items = draw(st.lists(int_item, max_size=3))
    if draw(st.integers(0, 9)) < 7:
        items.append(draw(st.tuples(st.just("dt/cfl"), pick(INT_VALUES["dt/cfl"]))))
    return flat(draw(st.permutations(items)))


integrate_args = mixed(int_grammar(), int_vocab)


def integrate_valid(t) -> bool:
    i, seen, last = 0, set(), {}
    while i < len(t):
        k = t[i]
        if k not in INT_KEYS or i + 1 >= len(t):
            return False
        x = num(t[i + 1])
        if x is None:
            return False
        ok = {"dt/cfl": 0 < x <= 1, "dt/force": 0 < x <= 1, "dt/visc": 0 < x <= 1,
              "shift": x > 0, "dt/max": x > 0, "dt/min": x >= 0}[k]
        if not ok:
            return False
        seen.add(k)
        last[k] = x
        i += 2
    if last.get("dt/min", 0.0) >= last.get("dt/max", sys.float_info.max):
        return False
    return "dt/cfl" in seen or not seen & {"dt/min", "dt/max", "dt/force", "dt/visc"}


@FUZZ
@given(integrate_args)
def test_fuzz_integrate(t):
    judge(PBOX, [PAIR, COEFF, "fix int all sphcast/integrate " + " ".join(t)],
          integrate_valid(t), r"fix sphcast/integrate")


# ------------------------------------------------------------------ fix sphcast/wall
WALL_WORDS = ["model", "slip", "normals", "velocity", "continuity", "paper", "adami", "free", "no",
              "normal", "approach", "auto", "nrm", "d2_nrm", "zero", "friction", "tension", "yes"]
wall_vocab = st.sampled_from(WALL_WORDS) | ANY
wall_item = st.one_of(
    st.tuples(st.just("model"), pick(["paper", "adami"])),
    st.tuples(st.just("slip"), pick(["free", "no"])),
    st.tuples(st.just("continuity"), pick(["normal", "approach"])),
    st.tuples(st.just("tension"), pick(["yes", "no"], ["maybe", "1"])),
    st.tuples(st.just("normals"), pick(["auto", "nrm", "d2_nrm"], ["zero", "d2_", "foo"])),
    st.tuples(st.just("velocity"), pick(["0", "0.01", "-0.02"], ["1e300", "-1e5"]),
              pick(["0", "0.01"], ["1e300"]), pick(["0"], ["1", "-0", "1e-310"])),
)
wall_args = mixed(
    st.tuples(pick(["fluid"], ["wall", "all", "empty", "nogroup"]),
              st.lists(wall_item, max_size=4).map(flat)).map(lambda a: [a[0]] + a[1]),
    wall_vocab)
wall_group = st.sampled_from(["wall"] * 6 + ["fluid", "all", "empty"])


def wall_valid(group, t):
    """True, False, or None where the outcome is not the model's to say."""
    if group != "wall":    # overlaps fix int (fluid, all) or is empty
        return False
    if len(t) < 1 or t[0] in ("wall", "nogroup") or t[0] not in ("fluid", "all", "empty"):
        return False
    model, noslip, approach, normals, vz = "paper", False, False, "auto", 0.0
    i = 1
    while i < len(t):
        k = t[i]
        need = 3 if k == "velocity" else 1
        if (k not in ("model", "slip", "normals", "velocity", "continuity", "tension")
                or i + need >= len(t)):
            return False
        v = t[i + 1]
        if k == "tension":
            if v not in ("yes", "no"):
                return False
        elif k == "model":
            if v not in ("paper", "adami"):
                return False
            model = v
        elif k == "slip":
            if v not in ("free", "no"):
                return False
            noslip = v == "no"
        elif k == "continuity":
            if v not in ("normal", "approach"):
                return False
            approach = v == "approach"
        elif k == "normals":
            normals = v
        else:
            xs = [num(w) for w in t[i + 1:i + 4]]
            if None in xs:
                return False
            vz = xs[2]
        i += 1 + need
    if vz != 0.0 or (model == "adami" and approach) or (model == "paper" and noslip):
        return False
    if normals not in ("auto", "nrm", "d2_nrm"):    # no such vector, or all zero: at the run
        return False
    if t[0] != "fluid":    # fluid group 'all' (walls excluded from wall-wall pairs), or empty
        return None
    return True


@settings(FUZZ, max_examples=400)
@given(wall_group, wall_args)
def test_fuzz_wall(group, t):
    judge(TANK, [f"fix w {group} sphcast/wall " + " ".join(t)], wall_valid(group, t),
          r"fix sphcast/wall")


# ------------------------------------------------------------------ fix sphcast/inlet
INLET_WORDS = ["dx", "shape", "rect", "disc", "velocity", "flow", "until/volume", "until/time",
               "rho", "square", "temperature"]
inlet_vocab = st.sampled_from(INLET_WORDS) | ANY
coord = pick(["0", "0.001", "-0.003", "0.002"], ["-0.04", "0.006", "0.01", "1", "-1e300"])
NORMALS = [("0", "0", "-1"), ("1", "0", "0"), ("0", "-1", "0"), ("0", "0", "1"), ("1", "0", "-1")]
ncomp_odd = ["1e200", "1e-200", "-0", "1e-310", "0"]
inlet_rate = st.one_of(
    st.tuples(st.just("velocity"), pick(["40", "100", "0.4"], ["1e6", "1e300", "0", "-40"])),
    st.tuples(st.just("flow"), pick(["2e-3", "2e-5"], ["1e-300", "1e300", "0"])),
)
inlet_kw = st.one_of(
    st.tuples(st.sampled_from(["until/volume", "until/time", "rho"]),
              pick(["1e-7", "1e-4", "1002.5", "1"], ["0", "-1", "1e300", "1e-300"])),
    inlet_rate,
)


@st.composite
def inlet_grammar(draw):
    shape = draw(pick(["disc", "rect"], ["square"]))
    t = [draw(pick(["1"], ["2", "0", "+1", "-1"])), draw(pick(["dx"])),
         draw(pick(["0.001", "0.0005"], ["1e-9", "1e-300", "0", "1e300"])),
         draw(pick(["shape"])), shape]
    t += [draw(coord) for _ in range(3)]
    t += [draw(pick([c], ncomp_odd)) for c in draw(st.sampled_from(NORMALS))]
    t.append(draw(pick(["0.008", "0.004"], ["0.0005", "1e300", "0.03", "0"])))
    if shape == "rect" or draw(st.integers(0, 9)) == 9:
        t.append(draw(pick(["0.006", "0.003"], ["0.0001", "1e300", "-0.003"])))
    t += flat([draw(inlet_rate)] + draw(st.lists(inlet_kw, max_size=2)))
    return t


inlet_args = mixed(inlet_grammar(), inlet_vocab, 16)


def _floor(x: float) -> float:
    return float(math.floor(x)) if math.isfinite(x) else x


def inlet_valid(t) -> bool:
    if len(t) < 12 or not INT_RE.match(t[0]) or int(t[0]) != 1:
        return False
    if t[1] != "dx" or t[3] != "shape" or t[4] not in ("rect", "disc"):
        return False
    dx = num(t[2])
    vals = [num(w) for w in t[5:12]]
    if dx is None or not dx > 0 or None in vals:
        return False
    c, n, size1 = vals[0:3], vals[3:6], vals[6]
    if not any(n) or not size1 > 0:
        return False
    i = 12
    if t[4] == "rect":
        size2 = num(t[12]) if len(t) > 12 else None
        if size2 is None or not size2 > 0:
            return False
        i = 13
    lo, hi = INLET_BOX[0::2], INLET_BOX[1::2]
    if not all(lo[k] <= c[k] <= hi[k] for k in range(3)):
        return False
    rate = []
    while i < len(t):
        k = t[i]
        if k not in ("velocity", "flow", "until/volume", "until/time", "rho") or i + 1 >= len(t):
            return False
        x = num(t[i + 1])
        if x is None or not x > 0:
            return False
        if k in ("velocity", "flow"):
            rate.append(k)
        i += 2
    if len(set(rate)) != 1:
        return False
    tol = 1e-9
    if t[4] == "rect":
        if sum(x == 0 for x in n) != 2:    # rect: normal along a box axis
            return False
        n1, n2 = _floor(size1 / dx + tol), _floor(size2 / dx + tol)
        return n1 * n2 <= 1e7 and n1 >= 1 and n2 >= 1
    r = 0.5 * size1
    m = -_floor(-r / dx) + 1.0    # ceil
    if 4.0 * m * m > 1e7:
        return False
    s = 0.5 * dx
    return s * s + s * s <= r * r * (1.0 + tol)    # the site nearest the centre is inside


@settings(FUZZ, max_examples=500)
@given(inlet_args)
def test_fuzz_inlet(t):
    judge(INLET, ["fix in metal sphcast/inlet " + " ".join(t)], inlet_valid(t),
          r"fix sphcast/inlet", run=["run 4"])


# ------------------------------------------------------------------ the harness itself
def test_harness_reports_a_crash():
    """A segfault in the child is a Crash for the parent, and the next attempt still runs."""
    w = Worker()
    try:
        with pytest.raises(Crash, match="crash"):
            w.ask({"setup": [SEGFAULT], "commands": [], "run": []})
        rep = w.ask({"setup": PBOX, "commands": [PAIR, COEFF, INTEGRATE], "run": RUN})
        assert rep["stage"] == "ok" and rep["natoms"] == 36 and rep["finite"]
    finally:
        w.stop()


if __name__ == "__main__":
    if sys.argv[1:] == ["--worker"]:
        _worker()
