"""Compare the installed packages with a lock file.

    python -m tools.lock_drift [LOCK]        (default: requirements.lock)

Prints every locked package whose installed version differs (or that is missing), and every
installed package the lock does not name; exits 0 either way: this is a report for the person
about to run ``make lock``, not a gate. The gate is ``tests/test_locked_environment.py``, which
fails when a direct dependency of the project differs from the lock.
"""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)")


def canonical(name: str) -> str:
    """PEP 503 normalized package name."""
    return re.sub(r"[-_.]+", "-", name).lower()


def read_lock(path: str | Path) -> dict[str, str]:
    """{canonical name: version} of the ``name==version`` lines of a pip-compile lock file."""
    pins = {}
    for line in Path(path).read_text().splitlines():
        m = _PIN.match(line.strip())
        if m:
            pins[canonical(m.group(1))] = m.group(2)
    return pins


def installed_versions() -> dict[str, str]:
    """{canonical name: version} of the distributions in the running environment."""
    return {canonical(d.metadata["Name"]): d.version for d in metadata.distributions()}


def direct_dependencies(pyproject: str | Path = ROOT / "pyproject.toml",
                        extras: tuple[str, ...] = ("test", "gpu")) -> list[str]:  # fmt: skip
    """Canonical names of the project's direct dependencies (and those of ``extras``)."""
    project = tomllib.loads(Path(pyproject).read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in extras:
        reqs += project.get("optional-dependencies", {}).get(extra, [])
    return [canonical(re.split(r"[\s<>=!~;\[]", r, maxsplit=1)[0]) for r in reqs]


def drift(lock: dict[str, str], installed: dict[str, str],
          names: list[str] | None = None) -> list[tuple[str, str | None, str | None]]:  # fmt: skip
    """(name, locked, installed) for each of ``names`` (default: all locked) that differs."""
    out = []
    for name in names if names is not None else sorted(lock):
        want, have = lock.get(name), installed.get(name)
        if want is not None and want != have:
            out.append((name, want, have))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.lock_drift",
                                description="Report the installed packages that differ from a "
                                            "lock file (exit 0 either way).")  # fmt: skip
    p.add_argument("lock", nargs="?", default=str(ROOT / "requirements.lock"),
                   help="a pip-compile lock file (default: requirements.lock)")
    lock_path = Path(p.parse_args(argv).lock)
    if not lock_path.is_file():
        p.error(f"no lock file at {lock_path}")
    lock, installed = read_lock(lock_path), installed_versions()
    changed = drift(lock, installed)
    extra = sorted(set(installed) - set(lock) - {"hb-drake", "pip", "setuptools", "wheel"})
    print(f"lock drift against {lock_path.name}: {len(changed)} differ, {len(extra)} not locked")
    for name, want, have in changed:
        print(f"  {name:28s} lock {want:16s} installed {have or '(missing)'}")
    for name in extra:
        print(f"  {name:28s} not in the lock     installed {installed[name]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
