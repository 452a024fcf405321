"""The metrics a sweep's cases are scored on: a registry that clients fill.

The runner (``sphcast.sweep.batch``) knows no client: it asks this registry for a metric by
name. A client module registers its metrics when it is imported, and names itself under the
entry point group ``sphcast.metrics`` (pyproject.toml), which the registry loads on first
use; a package of a user's own metrics registers the same way.

A metric is scored inside the case's worker, after its deck has run:

- ``score(lmp, rank0, finished=True) -> dict``: the metrics (rank 0's count), with
  ``ref_error`` the one number the reports compare; ``finished`` is False when the deck
  ended with an error and the metric can still give a verdict (``verdict_on_error``);
- ``after(lmp)``: optional, what the driver runs after the deck (a deck that sets a case up
  and leaves the run to the driver);
- ``deck_args(case_dir) -> list[str]``: optional, extra LAMMPS arguments (e.g. ``-var``);
- ``decks``: deck file names scored by this metric unless a sweep names another.

A family (``PREFIX:NAME``, e.g. ``stability:jet``) is a factory of metrics by name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

GROUP = "sphcast.metrics"


@dataclass(frozen=True)
class Metric:
    name: str
    score: Callable
    doc: str = ""
    after: Callable | None = None
    deck_args: Callable | None = None
    decks: tuple[str, ...] = ()
    verdict_on_error: bool = False


@dataclass(frozen=True)
class Family:
    prefix: str
    names: Callable[[], list[str]]
    make: Callable[[str], Metric]


_METRICS: dict[str, Metric] = {}
_FAMILIES: dict[str, Family] = {}
_loaded = False


def register(metric: Metric) -> Metric:
    _METRICS[metric.name] = metric
    return metric


def register_family(family: Family) -> Family:
    _FAMILIES[family.prefix] = family
    return family


register(Metric("none", lambda lmp, rank0, finished=True: {}, "no metric"))


def _load() -> None:
    """Import the modules named under the entry point group (once)."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    from importlib import import_module, metadata

    for ep in metadata.entry_points(group=GROUP):
        import_module(ep.value.split(":")[0])


def get(name: str) -> Metric | None:
    _load()
    if name in _METRICS:
        return _METRICS[name]
    prefix, sep, rest = name.partition(":")
    fam = _FAMILIES.get(prefix) if sep else None
    if fam is not None and rest in fam.names():
        return fam.make(rest)
    return None


def for_deck(deck_name: str) -> str:
    """The metric a deck's cases get when their sweep names none."""
    _load()
    for m in _METRICS.values():
        if deck_name in m.decks:
            return m.name
    return "none"


def describe() -> str:
    """The metric names, for an error message."""
    _load()
    text = ", ".join(_METRICS)
    if len(_METRICS) == 1 and not _FAMILIES:
        text += (f"; no module registered metrics under the entry point group {GROUP}: "
                 "install the package (pip install .) so that its metadata names them")
    for f in _FAMILIES.values():
        text += f", or {f.prefix}:NAME with NAME one of {', '.join(f.names())}"
    return text
