"""Every ``python -m MODULE`` that README.md and docs/ name exists and answers ``--help``.

The names are read from the Markdown itself, so a renamed or removed entry point fails here
until the page that names it is fixed. ``--help`` runs in one child process for all of them
(each module as ``python -m`` would run it, ``runpy`` with ``__main__``), so their shared
imports (drake, torch, mujoco) load once and a module that crashes the interpreter or hangs
cannot take the test process with it.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROJECT_PACKAGES = ("hb_drake", "training", "benchmarks", "rigs", "tools")
_COMMAND = re.compile(r"python(?:3(?:\.\d+)?)? -m ([A-Za-z_][\w.]*)")
HELP_TIMEOUT_S = 300  # all modules together, on a loaded 2-core machine

# Runs in the child: each module's ``--help`` as ``python -m`` runs it; prints one JSON line.
_CHILD = r"""
import contextlib, io, json, os, runpy, sys
os.environ.setdefault("MPLBACKEND", "Agg")
out = {}
for name in sys.argv[1:]:
    sys.argv = [name, "--help"]
    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
            runpy.run_module(name, run_name="__main__", alter_sys=True)
        code = 0
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except BaseException as e:  # an import error, a crash in main()
        code, buf = 1, io.StringIO(f"{type(e).__name__}: {e}")
    out[name] = [code, buf.getvalue()[:400]]
print("HELP-RESULTS " + json.dumps(out))
"""


def doc_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def named_modules() -> dict[str, list[str]]:
    """Project modules named as ``python -m MODULE`` -> the pages naming them."""
    found: dict[str, list[str]] = {}
    for page in doc_files():
        for name in _COMMAND.findall(page.read_text(encoding="utf-8")):
            name = name.rstrip(".")
            if name.split(".")[0] in PROJECT_PACKAGES:
                found.setdefault(name, []).append(str(page.relative_to(ROOT)))
    return found


def test_the_pages_name_entry_points():
    names = named_modules()
    assert "hb_drake.diagrams.rally" in names and "hb_drake.diagrams.replay" in names, names
    assert _COMMAND.findall("run `python -m training.train --stage 1`") == ["training.train"]


def test_every_named_module_exists():
    missing = {n: pages for n, pages in named_modules().items()
               if importlib.util.find_spec(n.split(".")[0]) is None
               or importlib.util.find_spec(n) is None}  # fmt: skip
    assert not missing, f"named in the docs but not importable: {missing}"


def test_every_named_module_answers_help():
    names = sorted(named_modules())
    r = subprocess.run([sys.executable, "-c", _CHILD, *names], cwd=ROOT, capture_output=True,
                       text=True, timeout=HELP_TIMEOUT_S)  # fmt: skip
    line = next((ln for ln in r.stdout.splitlines() if ln.startswith("HELP-RESULTS ")), None)
    assert line is not None, f"the --help child died (exit {r.returncode}): {r.stderr[-2000:]}"
    results = json.loads(line.removeprefix("HELP-RESULTS "))
    failed = {n: res for n, res in results.items() if res[0] != 0}
    assert not failed, f"python -m MODULE --help did not exit 0: {failed}"
    assert all("usage" in res[1].lower() for res in results.values()), results
    assert sorted(results) == names


def test_the_repository_map_lists_every_package():
    """The README's map names each package of the tree (hb_drake's subpackages and the top-level
    ones) and nothing that is not there, so a move shows up here until the map follows it."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = text.split("## Repository map", 1)[1].split("```", 2)[1]
    mapped = {m.group(1).rstrip("/") for m in re.finditer(r"^(\S+/)\s", block, re.MULTILINE)}
    real = {f"hb_drake/{d.name}" for d in (ROOT / "hb_drake").iterdir()
            if (d / "__init__.py").is_file()}  # fmt: skip
    real |= {top for top in (*PROJECT_PACKAGES[1:], "tests") if (ROOT / top).is_dir()}
    assert mapped == real, f"only in the map: {mapped - real}; only in the tree: {real - mapped}"
