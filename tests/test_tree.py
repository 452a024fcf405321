"""The project carries everything it needs: no tracked file names a path outside the
repository (a user's clone has nothing beside it) or a development machine's folders.

The patterns are built from pieces so that this file does not match itself.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SHARED = "sha" + "red"
#: Paths that only a development checkout has beside it.
OUTSIDE = re.compile(r"\.\./" + SHARED + r"\b|\b" + SHARED + r"/(reference|paper)\b")
#: An absolute path: a slash at the start of a word followed by two path parts.
ABSOLUTE = re.compile(r"(^|[\s`\"'(=])(/[A-Za-z0-9_.-]+/[A-Za-z0-9_.-]+)")
#: Absolute paths that are no machine's own: standard system folders and placeholders.
SYSTEM = ("/usr/", "/dev/", "/proc/", "/tmp/", "/etc/", "/bin/", "/opt/", "/sys/", "/lib/",
          "/var/", "/path/", "/to/")
#: Top folders of a development machine's own files.
MACHINE = ("/" + "work/", "/" + "root/", "/" + "home/", "/" + "Users/", "/" + "mnt/")


def tracked_text_files():
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    for name in out.decode().split("\0"):
        p = ROOT / name
        if not name or not p.is_file():
            continue
        data = p.read_bytes()
        if b"\0" in data[:8192]:
            continue                      # binary (STL, PNG)
        yield name, data.decode("utf-8", errors="replace")


def offending_lines(text: str):
    for k, line in enumerate(text.splitlines(), 1):
        if OUTSIDE.search(line):
            yield k, line
            continue
        for m in ABSOLUTE.finditer(line):
            path = m.group(2)
            if "://" in line[max(0, m.start(2) - 8):m.start(2) + 1]:
                continue                  # part of a URL
            if path.startswith(MACHINE) or not path.startswith(SYSTEM):
                yield k, line
                break


def test_patterns_catch_what_they_should():
    bad = ["see ../" + SHARED + "/" + "reference/x.csv", SHARED + "/" + "paper/model.md",
           'deck "/' + 'work/main/inputs/in.x"', "--work /" + "home/me/runs"]
    good = ["/usr/bin/env bash", "a speed of 3 m/s", "https://example.org/a/b",
            "/tmp/bld-kgc", "plugin load /path/to/sphcastplugin.so"]
    assert all(list(offending_lines(b)) for b in bad)
    assert not any(list(offending_lines(g)) for g in good)


def test_no_tracked_file_names_a_path_outside_the_repository():
    found = []
    for name, text in tracked_text_files():
        if name.startswith(".ci/") or name == ".gitignore":
            continue                      # CI's own script; ignore patterns ("/build/")
        found += [f"{name}:{k}: {line.strip()[:120]}" for k, line in offending_lines(text)]
    assert not found, "tracked files name paths outside the repository:\n" + "\n".join(found)


def test_reference_data_ships_with_the_package():
    from sphcast.verify.cases import martin_moyce_front, reference_file

    front = martin_moyce_front()
    height = martin_moyce_front("height")
    # Martin & Moyce n^2 = 2, Table 2: T = 1.19 at Z = 1.44 (their clock's pin), 15 points
    assert front.shape == (15, 2) and tuple(front[2]) == (1.19, 1.44)
    assert height.shape[1] == 2 and height[0, 1] == pytest.approx(0.94)
    with pytest.raises(FileNotFoundError, match="dambreak/none.csv"):
        reference_file("dambreak", "none.csv")
    # every shipped table states where it comes from
    from importlib import resources

    for f in resources.files("sphcast").joinpath("data", "reference", "dambreak").iterdir():
        if f.name.endswith(".csv"):
            assert f.read_text().startswith("# Martin & Moyce (1952)"), f.name


#: Development history words: a work session or a tracker item followed by its number.
HISTORY = re.compile(r"\b(" + "sess" + "ion|iss" + r"ue)s? #?[0-9]+", re.I)


def test_patterns_catch_history_words():
    assert HISTORY.search("measured in Sess" + "ion 12 on 2 ranks")
    assert HISTORY.search("(iss" + "ue 4's acceptance)")
    assert not HISTORY.search("an issue with 4 ranks") and not HISTORY.search("session")


def test_no_tracked_doc_or_source_speaks_of_its_history():
    """The docs state what is; history lives in git and CHANGELOG.md (by version)."""
    found = []
    for name, text in tracked_text_files():
        if name.startswith(".ci/") or name == "CHANGELOG.md":
            continue
        found += [f"{name}:{k}: {line.strip()[:100]}" for k, line in
                  enumerate(text.splitlines(), 1) if HISTORY.search(line)]
    assert not found, f"{len(found)} lines speak of development history:\n" + "\n".join(found[:40])


def test_every_report_subcommand_answers_help():
    """Every tool of the sphcast command's table imports and parses: `sphcast NAME --help`."""
    import subprocess
    import sys

    from sphcast.cli import REPORTS

    for name in REPORTS:
        p = subprocess.run([sys.executable, "-m", "sphcast", name, "--help"],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 0 and "usage" in p.stdout.lower(), (name, p.stderr[-1500:])

