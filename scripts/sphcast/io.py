"""Input and output helpers shared by the sphcast tools.

``public_path`` / ``public_argv``: what a report or a committed file may say of a path. A
report names the command that made it; an absolute path of the machine that ran it means
nothing on another one, so paths inside the working folder are written relative to it and
others by their last two parts.
"""

from __future__ import annotations

import os
from pathlib import Path


def public_path(p: str | os.PathLike) -> str:
    """``p`` as a report may print it: relative to the working folder when inside it, the
    last two parts of the path otherwise (never a machine's absolute path)."""
    s = str(p)
    if not os.path.isabs(s):
        return s
    try:
        return os.path.relpath(s, Path.cwd()) if Path(s).resolve().is_relative_to(
            Path.cwd().resolve()) else str(Path(*Path(s).parts[-2:]))
    except ValueError:
        return str(Path(*Path(s).parts[-2:]))


def public_argv(argv: list[str]) -> list[str]:
    """A command line with every absolute path replaced by its ``public_path``."""
    return [public_path(a) if os.path.isabs(a) else a for a in argv]
