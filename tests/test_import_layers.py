"""One-way imports: the layers of ``hb_drake`` import downward only, ``hb_drake`` never imports
``training``, ``rigs``, ``benchmarks`` or ``tools``, and no module imports itself through others
(no cycle). Imports are read with ``ast`` from the source, including those inside functions (a
lazy import is still a dependency), so a new cycle or back edge fails here before it runs.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TOP_PACKAGES = ("hb_drake", "training", "rigs", "benchmarks", "tools")

# hb_drake's layers, bottom first: a module may import its own layer and the ones below.
LAYERS = (
    ("hb_drake.atomic_file", "hb_drake.config"),
    ("hb_drake.models",),
    ("hb_drake.physics",),
    ("hb_drake.kinematics", "hb_drake.control", "hb_drake.policies"),
    ("hb_drake.systems",),
    ("hb_drake.verification",),
    ("hb_drake.diagrams",),
    ("hb_drake.evaluation",),
)
# Which top-level packages each may import (besides itself and third-party code).
ALLOWED_TOP = {
    "hb_drake": set(),
    "training": {"hb_drake"},
    "rigs": {"hb_drake"},
    "tools": set(),
    "benchmarks": {"hb_drake", "training", "rigs"},
}


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def discover(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the project's packages: dotted name -> file."""
    mods = {}
    for top in TOP_PACKAGES:
        for f in sorted((root / top).rglob("*.py")):
            mods[module_name(f, root)] = f
    return mods


def imports_of(name: str, source: str, modules) -> set[str]:
    """The project modules ``name`` imports (anywhere in its source), resolved to module names:
    ``from a.b import c`` is ``a.b.c`` when that is a module, else ``a.b``; the packages above
    an imported module count too (Python runs their ``__init__``), except the importer's own."""
    is_pkg = modules.get(name, Path()).name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.add(sub if sub in modules else target)
    own_ancestors = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
    out = set()
    for t in found:
        parts = t.split(".")
        for i in range(1, len(parts) + 1):
            m = ".".join(parts[:i])
            if m in modules and m != name and m not in own_ancestors:
                out.add(m)
    return out


def import_graph(modules) -> dict[str, set[str]]:
    return {m: imports_of(m, f.read_text(), modules) for m, f in modules.items()}


def layer_of(module: str) -> int | None:
    for rank, names in enumerate(LAYERS):
        if any(module == n or module.startswith(n + ".") for n in names):
            return rank
    return None


def back_edges(graph) -> list[str]:
    """Imports that break the package rules or go up hb_drake's layers."""
    bad = []
    for src, targets in sorted(graph.items()):
        top = src.split(".")[0]
        for dst in sorted(targets):
            dtop = dst.split(".")[0]
            if dtop != top and dtop not in ALLOWED_TOP[top]:
                bad.append(f"{src} imports {dst} ({top} must not import {dtop})")
                continue
            if top == dtop == "hb_drake":
                ls, ld = layer_of(src), layer_of(dst)
                if ls is None or ld is None:
                    if src != "hb_drake" and dst != "hb_drake":
                        bad.append(f"{src} -> {dst}: a package missing from LAYERS")
                elif ld > ls:
                    bad.append(f"{src} (layer {ls}) imports {dst} (layer {ld})")
    return bad


def cycles(graph) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan's algorithm)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


@pytest.fixture(scope="module")
def graph():
    return import_graph(discover())


def test_the_graph_sees_the_packages(graph):
    assert "hb_drake.diagrams.rally_build" in graph
    assert "hb_drake.systems.serve_machine" in graph["hb_drake.diagrams.rally_build"]
    assert "hb_drake.physics.serves" in graph["hb_drake.systems.serve_machine"]


def test_no_back_edges(graph):
    bad = back_edges(graph)
    assert not bad, "imports against the layers:\n" + "\n".join(bad)


def test_no_import_cycles(graph):
    found = cycles(graph)
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_the_checks_catch_a_cycle_and_a_back_edge(tmp_path):
    """The rules fail on a made-up tree: physics importing systems (a back edge and, with the
    systems module importing physics, a cycle), and hb_drake importing training."""
    files = {
        "hb_drake/__init__.py": "",
        "hb_drake/physics/__init__.py": "",
        "hb_drake/physics/a.py": "def f():\n    from hb_drake.systems import b\n",
        "hb_drake/systems/__init__.py": "",
        "hb_drake/systems/b.py": "from hb_drake.physics.a import f\nimport training.c\n",
        "training/__init__.py": "",
        "training/c.py": "from hb_drake.systems.b import f\n",
    }
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    mods = {}
    for top in ("hb_drake", "training"):
        for f in sorted((tmp_path / top).rglob("*.py")):
            mods[module_name(f, tmp_path)] = f
    g = import_graph(mods)
    bad = back_edges(g)
    assert any("hb_drake.physics.a (layer 2) imports hb_drake.systems.b (layer 4)" in b
               for b in bad)  # fmt: skip
    assert any("hb_drake must not import training" in b for b in bad)
    assert cycles(g) == [["hb_drake.physics.a", "hb_drake.systems.b", "training.c"]]
