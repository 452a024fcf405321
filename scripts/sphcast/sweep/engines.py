"""Where `sphcast batch` runs its cases: the local pool of processes (the default), or an
existing engine through submitit (Slurm, or submitit's local executor). Every engine runs the
same worker command in the case's folder; the worker writes the case's metrics.json
atomically, so the results folder, resume and `--retry-errors` are the engine's business
nowhere: a case is finished when its metrics.json exists, whoever ran it.

Each engine's `start(cmd, cwd, env, out)` returns a handle with `poll()` (None while
running, else the exit status), `kill()` and `returncode`, the part of `subprocess.Popen`
the sweep loop uses.
"""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

ENGINES = ("local", "submitit-local", "slurm")


class EngineError(Exception):
    pass


def _pdeathsig() -> None:
    """Linux: the worker dies with the sweep process (prctl PR_SET_PDEATHSIG)."""
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)
    except Exception:
        pass


class _LocalHandle:
    def __init__(self, cmd, cwd, env, out: Path):
        self._f = open(out, "w")
        self.p = subprocess.Popen(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                                  stdout=self._f, stderr=subprocess.STDOUT,
                                  start_new_session=True, preexec_fn=_pdeathsig)

    @property
    def returncode(self):
        return self.p.returncode

    def poll(self):
        rc = self.p.poll()
        if rc is not None:
            self._f.close()
        return rc

    def kill(self) -> None:
        try:
            os.killpg(self.p.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.p.wait()
        self._f.close()


class LocalPool:
    """Processes on this machine (the sweep loop keeps at most --jobs of them running)."""

    name = "local"

    def start(self, cmd, cwd, env, out: Path):
        return _LocalHandle(cmd, cwd, env, out)

    def close(self) -> None:
        pass


def run_command(cmd: list[str], cwd: str, env: dict, out: str) -> int:
    """The job an engine runs: the worker command, its output into `out`; its exit status."""
    with open(out, "w") as f:
        return subprocess.run(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=f,
                              stderr=subprocess.STDOUT).returncode


class _JobHandle:
    def __init__(self, job):
        self.job = job
        self.returncode = None

    def poll(self):
        if self.returncode is None and self.job.done():
            try:
                self.returncode = int(self.job.result())
            except Exception:    # the engine lost the job (cancelled, node failure, ...)
                self.returncode = -1
        return self.returncode

    def kill(self) -> None:
        try:
            self.job.cancel()
        except Exception:
            pass
        if self.returncode is None:
            self.returncode = -9


class SubmititEngine:
    """submitit: `slurm` submits each case as a Slurm job (`--engine-opt partition=...`,
    any `slurm_*` parameter of submitit without the prefix), `submitit-local` runs them as
    local jobs through the same path (for testing the engine without a cluster)."""

    def __init__(self, kind: str, folder: Path, ranks: int, timeout: float | None,
                 options: dict[str, str]):
        try:
            import submitit
        except ImportError:
            raise EngineError(f"--engine {kind} needs submitit (pip install submitit)") from None
        self.name = kind
        folder.mkdir(parents=True, exist_ok=True)
        if kind == "slurm":
            ex = submitit.AutoExecutor(folder=str(folder), cluster="slurm")
            params = {"slurm_" + k: v for k, v in options.items()}
            params.update(tasks_per_node=1, cpus_per_task=ranks)
        else:
            ex = submitit.AutoExecutor(folder=str(folder), cluster="local")
            if options:
                raise EngineError(f"--engine {kind} takes no --engine-opt "
                                  f"(given: {', '.join(options)})")
            params = {}
        if timeout:
            params["timeout_min"] = max(1, int(timeout / 60 + 1))
        try:
            ex.update_parameters(**params)
        except Exception as e:    # an unknown Slurm parameter
            raise EngineError(f"--engine-opt: {e}") from None
        self.ex = ex

    def start(self, cmd, cwd, env, out: Path):
        return _JobHandle(self.ex.submit(run_command, list(cmd), str(cwd), dict(env), str(out)))

    def close(self) -> None:
        pass


def make_engine(kind: str, outdir: Path, ranks: int, timeout: float | None,
                options: list[str] | None = None):
    opts = {}
    for o in options or []:
        if "=" not in o:
            raise EngineError(f"--engine-opt {o}: write KEY=VALUE (e.g. partition=short)")
        k, v = o.split("=", 1)
        opts[k] = v
    if kind == "local":
        if opts:
            raise EngineError("--engine-opt needs --engine slurm")
        return LocalPool()
    if kind in ("submitit-local", "slurm"):
        return SubmititEngine(kind, outdir / "engine", ranks, timeout, opts)
    raise EngineError(f"--engine {kind}: unknown (one of {', '.join(ENGINES)})")
