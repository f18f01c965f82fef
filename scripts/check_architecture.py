"""Check the layer contract of ``src/bagwec`` (run by ``make lint`` after ruff).

Every module belongs to the layer named by its subpackage, in pipeline order::

    config < statics < hydro < frequency < timedomain < fmu < validation < plotting
           < workflow < cli

The top-level ``bagwec/__init__.py`` is the public API: it may import (or lazily name)
anything, and the other modules may take only its dunder names (``__version__``) from it.

The rules, for every import statement anywhere in a module (inside functions too):

1. no import of a module of a higher layer;
2. no import cycle between modules;
3. no taking another module's private names: ``from bagwec.a.b import _x`` and
   ``b._x`` on a name bound to a bagwec module by an import;
4. no relative imports (``from . import x``), and every module is in a layer.

Each violation is printed as ``file:line: message``; the exit status is 1 if there is any.
Standard library only (``ast``), so it runs before the package's dependencies are installed.

Usage: ``python scripts/check_architecture.py [PACKAGE_DIR]`` (default: ``src/bagwec`` next
to this script's folder).
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

LAYERS = (
    "config",
    "statics",
    "hydro",
    "frequency",
    "timedomain",
    "fmu",
    "validation",
    "plotting",
    "workflow",
    "cli",
)

# TEMPORARY exceptions, each owned by the person rewriting that code, who deletes the entry
# with the code. An entry that no longer matches any import is itself a violation, so a
# stale one cannot linger. Key: (importing module, imported module or module.name).
ALLOWED: dict[tuple[str, str], str] = {}  # (importer, imported): why; empty: no exceptions


@dataclass(frozen=True)
class Violation:
    path: Path
    line: int
    message: str

    def __str__(self) -> str:
        path = self.path.resolve()
        try:
            path = path.relative_to(Path.cwd())
        except ValueError:
            pass
        return f"{path}:{self.line}: {self.message}"


@dataclass(frozen=True)
class Edge:
    source: str  # importing module
    target: str  # imported module
    line: int


def module_name(package_dir: Path, path: Path) -> str:
    parts = [package_dir.name, *path.relative_to(package_dir).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> str | None:
    """The layer of a module name: its first subpackage; None for the top-level package."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def is_private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


class _Imports(ast.NodeVisitor):
    """Collect the imports (edges) and private-name uses of one module."""

    def __init__(self, package: str, modules: set[str], source: str):
        self.package = package
        self.modules = modules
        self.source = source
        self.edges: list[Edge] = []
        self.private: list[tuple[int, str]] = []  # (line, "module.name")
        self.api: list[tuple[int, str]] = []  # names taken from the top-level package
        self.relative: list[int] = []
        self.aliases: dict[str, str] = {}  # local name -> bagwec module it is bound to

    def _ours(self, name: str) -> bool:
        return name == self.package or name.startswith(self.package + ".")

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            if not self._ours(alias.name):
                continue
            self.edges.append(Edge(self.source, alias.name, node.lineno))
            if alias.name == self.package:
                self.api.append((node.lineno, f"import {self.package}"))
            if alias.asname:
                self.aliases[alias.asname] = alias.name
            else:  # `import a.b.c` binds `a`
                self.aliases[alias.name.split(".")[0]] = self.package

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        if node.level:
            self.relative.append(node.lineno)
            return
        base = node.module or ""
        if not self._ours(base):
            return
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            if sub in self.modules:  # `from bagwec.a import b`, b a module
                self.edges.append(Edge(self.source, sub, node.lineno))
                self.aliases[alias.asname or alias.name] = sub
                if is_private(alias.name):
                    self.private.append((node.lineno, sub))
                continue
            self.edges.append(Edge(self.source, base, node.lineno))
            if base == self.package and not alias.name.startswith("__"):
                self.api.append((node.lineno, f"from {base} import {alias.name}"))
            if is_private(alias.name) and base != self.source:
                self.private.append((node.lineno, sub))

    def visit_Attribute(self, node: ast.Attribute) -> None:
        if isinstance(node.value, ast.Name) and is_private(node.attr):
            module = self.aliases.get(node.value.id)
            if module is not None and module != self.source:
                self.private.append((node.lineno, f"{module}.{node.attr}"))
        self.generic_visit(node)


def _cycles(edges: list[Edge]) -> list[list[str]]:
    """Strongly connected components with more than one module (or a self-import)."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.source, set()).add(e.target)
        graph.setdefault(e.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(v: str) -> None:  # Tarjan; the graphs here are small, recursion is fine
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph[v]:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return components


def _cycle_path(component: list[str], edges: list[Edge]) -> list[Edge]:
    """One closed path through the component, starting at its first module (BFS)."""
    members = set(component)
    start = component[0]
    inner = [e for e in edges if e.source in members and e.target in members]
    previous: dict[str, Edge] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for e in inner:
                if e.source != v:
                    continue
                if e.target == start:
                    path = [e]
                    while path[0].source != start:
                        path.insert(0, previous[path[0].source])
                    return path
                if e.target not in previous:
                    previous[e.target] = e
                    nxt.append(e.target)
        frontier = nxt
    raise AssertionError("a strongly connected component has a cycle")


def check(package_dir: Path, allowed: dict | None = None) -> list[Violation]:
    """All violations of the layer contract in the package at ``package_dir``.

    ``allowed`` is the allow-list (default: ``ALLOWED``); an entry that matches nothing is
    reported as stale.
    """
    package_dir = Path(package_dir)
    allowed = ALLOWED if allowed is None else allowed
    package = package_dir.name
    files = sorted(package_dir.rglob("*.py"))
    paths = {module_name(package_dir, f): f for f in files}
    modules = set(paths)
    violations: list[Violation] = []
    edges: list[Edge] = []
    used: set[tuple[str, str]] = set()

    for module, path in sorted(paths.items()):
        layer = layer_of(module)
        if layer is not None and layer not in LAYERS:
            violations.append(Violation(path, 1, f"module {module} is in no layer "
                                                  f"(layers: {', '.join(LAYERS)})"))
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        found = _Imports(package, modules, module)
        found.visit(tree)
        edges.extend(found.edges)
        for line in found.relative:
            violations.append(Violation(path, line, "relative import; write the absolute "
                                                    f"{package}.… name"))
        if layer is None:  # the public API may import anything
            continue
        for line, what in found.api:
            violations.append(Violation(path, line, f"`{what}`: import from the defining "
                                                    "module, not the public API"))
        for line, name in found.private:
            if (module, name) in allowed:
                used.add((module, name))
                continue
            violations.append(Violation(path, line, f"{module} uses the private name {name}"))
        for e in found.edges:
            target_layer = layer_of(e.target)
            if target_layer not in LAYERS or layer not in LAYERS:
                continue
            if LAYERS.index(target_layer) > LAYERS.index(layer):
                if (module, e.target) in allowed:
                    used.add((module, e.target))
                    continue
                violations.append(Violation(
                    path, e.line, f"upward import: {module} ({layer}) imports "
                                  f"{e.target} ({target_layer})"))

    for component in _cycles(edges):
        path = _cycle_path(component, edges)
        chain = " -> ".join([e.source for e in path] + [path[0].source])
        for e in path:
            violations.append(Violation(paths.get(e.source, Path(e.source)), e.line,
                                        f"import cycle: {chain}"))

    script = Path(__file__).read_text(encoding="utf-8").splitlines()
    for key in sorted(set(allowed) - used):
        line = next((i for i, text in enumerate(script, 1) if f'"{key[0]}"' in text
                     and f'"{key[1]}"' in text), 1)
        violations.append(Violation(Path(__file__), line,
                                    f"stale allow-list entry {key}: nothing matches it, "
                                    "delete it from ALLOWED"))
    return sorted(set(violations), key=lambda v: (str(v.path), v.line, v.message))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) > 1:
        print("usage: check_architecture.py [PACKAGE_DIR]", file=sys.stderr)
        return 2
    default = Path(__file__).resolve().parent.parent / "src" / "bagwec"
    package_dir = Path(argv[0]) if argv else default
    if not (package_dir / "__init__.py").is_file():
        print(f"check_architecture: {package_dir} is not a package (no __init__.py)",
              file=sys.stderr)
        return 2
    violations = check(package_dir)
    for v in violations:
        print(v)
    if violations:
        print(f"{len(violations)} layer-contract violation(s)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
