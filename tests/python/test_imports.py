"""python/roadsim imports run one way: no module reaches itself again through its imports.

The graph is read with `ast` from the source, not by importing it, and counts every import
statement wherever it stands (module level and inside functions alike: a function-level
import only defers a circle to the first call). Imports under `if TYPE_CHECKING:` are left
out: they never run, they only name types for the annotations. `from pkg import name` is an
edge to the submodule `pkg.name` where there is one, else to `pkg`; importing a module also
runs every package above it that the importer is not itself inside (`from .plants.brush import
x` in roadsim.paper runs roadsim/plants/__init__.py).

Needs no FMU.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def modules(root: Path, package: str) -> dict[str, Path]:
    """Dotted name -> file of every module of `package` (root/package/**.py)."""
    out = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """(node, type_only) of every Import/ImportFrom; type_only under `if TYPE_CHECKING:`."""
    def walk(node, type_only):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking(child.test):
                for n in child.body:
                    yield from walk_one(n, True)
                for n in child.orelse:
                    yield from walk_one(n, type_only)
            else:
                yield from walk_one(child, type_only)

    def walk_one(node, type_only):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, type_only
        yield from walk(node, type_only)

    yield from walk(tree, False)


def import_graph(root: Path, package: str) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(runtime edges, type-only edges): module -> the modules of `package` it imports."""
    mods = modules(root, package)
    runtime: dict[str, set[str]] = {m: set() for m in mods}
    type_only: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        here = name.split(".") if is_pkg else name.split(".")[:-1]  # the importer's package
        ancestors = {".".join(here[:i]) for i in range(1, len(here) + 1)}
        for node, only_types in _imports(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                if node.level:
                    base = here[:len(here) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                for a in node.names:
                    sub = f"{stem}.{a.name}"
                    targets.append(sub if sub in mods else stem)
            edges = type_only[name] if only_types else runtime[name]
            for t in targets:
                parts = t.split(".")
                for i in range(1, len(parts) + 1):
                    prefix = ".".join(parts[:i])
                    # A package the importer is inside is already initialising: no edge.
                    if prefix in mods and prefix != name and (prefix == t or prefix not in ancestors):
                        edges.add(prefix)
    return runtime, type_only


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected set of more than one module (or a module importing itself),
    sorted: each is an import circle."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def test_roadsim_has_no_import_circle():
    runtime, _ = import_graph(ROOT / "python", "roadsim")
    assert "roadsim.tire" in runtime and "roadsim.plants.brush" in runtime  # the walk saw the tree
    assert "roadsim.params" in runtime["roadsim.tire"]
    assert circles(runtime) == []


def test_type_only_imports_close_no_circle_either():
    """With the `if TYPE_CHECKING:` imports added, still no circle: a type-only import cannot
    fail at run time, but one that closes a circle (roadsim.tire's of params, against params'
    function-level import of tire, before the two were untangled) still ties two modules into
    one, so it is held to the same rule."""
    runtime, type_only = import_graph(ROOT / "python", "roadsim")
    both = {m: runtime[m] | type_only[m] for m in runtime}
    assert circles(both) == []


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_the_checker_finds_circles(tmp_path):
    """A synthetic package: a → b at module level, b → a inside a function, a → sub.x → a
    through a parent-relative import, c ⇄ d closed only by a type-only import, and sub.y's
    `from . import x` (no edge to its own, initialising package)."""
    _write(tmp_path, {
        "pkg/__init__.py": "",
        "pkg/a.py": "from . import b\nfrom .sub import x\n",
        "pkg/b.py": "def f():\n    from .a import thing\n    return thing\n",
        "pkg/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .d import T\n",
        "pkg/d.py": "import pkg.c\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/x.py": "from ..a import thing\n",
        "pkg/sub/y.py": "from . import x\n",
    })
    runtime, type_only = import_graph(tmp_path, "pkg")
    assert runtime["pkg.b"] == {"pkg.a"}
    assert runtime["pkg.a"] == {"pkg.b", "pkg.sub", "pkg.sub.x"}
    assert runtime["pkg.sub.y"] == {"pkg.sub.x"}  # its own package is already initialising
    assert type_only["pkg.c"] == {"pkg.d"} and runtime["pkg.c"] == set()
    assert circles(runtime) == [["pkg.a", "pkg.b", "pkg.sub.x"]]
    both = {m: runtime[m] | type_only[m] for m in runtime}
    assert ["pkg.c", "pkg.d"] in circles(both)
