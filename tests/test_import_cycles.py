"""The package's import graph: no circles, and no reach-ins into another package's private files.

Read statically with ``ast`` (no module of spinax, and no JAX, is imported), so the test takes a
fraction of a second.

Which imports count:

* **Circles**: the imports that run when a module is imported, i.e. those at module level,
  including inside ``try``/``if`` blocks but not inside ``if TYPE_CHECKING:`` (never run) nor
  inside functions (run on first call, after every module has loaded: ``spinax.__getattr__``
  loads subpackages that way, and the command line loads JAX late that way). Importing
  ``spinax.a.b`` also runs ``spinax/a/__init__.py``, so the edge goes to ``spinax.a`` as well,
  unless the importer is itself inside ``spinax.a`` (then that ``__init__`` is already running).
* **Reach-ins**: every import, wherever it is (a lazy import inside a function depends on the
  private file just as much). A module or name whose name starts with ``_`` is private to the
  package that holds it: ``spinax.a._b`` (or ``from spinax.a.c import _d``) may be imported
  only from inside ``spinax.a``. The one exception is the top level: ``spinax._x`` (a shared
  helper module such as ``spinax._shapes``, or a private room such as ``spinax._integrate``
  imported through its ``__init__``) may be imported from anywhere in spinax; what lies inside
  a private room (``spinax._x._y``) is private to that room like any other.

  What two packages share lives in a top-level helper (``spinax._math``, ``spinax._shapes``,
  ``spinax._components``, ``spinax._validation``, ``spinax._atomic``) or is exported by the
  owning package's ``__init__`` (``spinax.models.split_damping``, ``spinax._integrate``'s
  checks). ``FRIENDS`` names the one deliberate exception: ``spinax.special`` is the closed
  forms' own library, and ``spinax.exact`` calls its kernels (the Landen data of ``ellipj``
  computed once for many arguments, the reduced Legendre integrals) that are not public API.
"""

import ast
import functools
import itertools
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parent.parent / "src"
PACKAGE = "spinax"
# importer package -> the package whose private modules it may import (see the docstring)
FRIENDS = {"spinax.exact": "spinax.special"}


def _modules() -> dict[str, pathlib.Path]:
    """Every module of the package by dotted name (a package by its ``__init__``)."""
    modules = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


MODULES = _modules()


@functools.cache
def _tree(name: str) -> ast.Module:
    return ast.parse(MODULES[name].read_text(encoding="utf-8"), str(MODULES[name]))


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.Module, module_level_only: bool):
    """The ``Import``/``ImportFrom`` nodes, optionally only those that run at import time."""
    found = []

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                if top or not module_level_only:
                    found.append(child)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                if not module_level_only:
                    visit(child, top)
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                visit(child, False)
            else:
                visit(child, top)

    visit(tree, True)
    return found


def _targets(importer: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The dotted names an import refers to, inside the package only: modules, or for
    ``from m import x`` where ``x`` is not a module, ``m.x`` (an attribute of module ``m``)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == PACKAGE]
    if node.level:
        base = importer.split(".")
        if not _is_package(importer):
            base.pop()
        base = base[: len(base) - (node.level - 1)]
        origin = ".".join(base + ([node.module] if node.module else []))
    else:
        origin = node.module or ""
    if origin.split(".")[0] != PACKAGE:
        return []
    return [
        f"{origin}.{a.name}"
        if f"{origin}.{a.name}" in MODULES or a.name.startswith("_")
        else origin
        for a in node.names
        if a.name != "*"
    ] or [origin]


def _module_of(target: str) -> str:
    """The module a target lives in (itself, or the module of which it is an attribute)."""
    while target not in MODULES:
        target = target.rpartition(".")[0]
    return target


def _is_inside(importer: str, package: str) -> bool:
    return importer == package or importer.startswith(package + ".")


@functools.cache
def _graph() -> dict[str, frozenset[str]]:
    """Module -> the modules its import runs (module-level imports, and the packages above)."""
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for importer in MODULES:
        for node in _imports(_tree(importer), module_level_only=True):
            for target in _targets(importer, node):
                module = _module_of(target)
                parts = module.split(".")
                for depth in range(1, len(parts) + 1):
                    ran = ".".join(parts[:depth])
                    if ran != importer and not _is_inside(importer, ran):
                        graph[importer].add(ran)
    return {name: frozenset(edges) for name, edges in graph.items()}


def _cycle(graph: dict[str, frozenset[str]] | dict[str, set[str]]) -> list[str] | None:
    """One cycle of the graph as a list of modules (first repeated at the end), or ``None``."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def _owner(target: str) -> str | None:
    """The package a private target belongs to, or ``None`` if the target is not private."""
    module = _module_of(target)
    if target != module and target.rpartition(".")[2].startswith("_"):  # a private name
        return module if _is_package(module) else module.rpartition(".")[0]
    parts = module.split(".")
    for i in range(2, len(parts)):  # parts[1] is the shared top level (see the docstring)
        if parts[i].startswith("_") and not parts[i].startswith("__"):
            return ".".join(parts[:i])
    return None


def _reach_ins() -> list[str]:
    """``importer (line): target`` for each import of a private module or name from outside
    the package that owns it."""
    bad = []
    for importer in MODULES:
        for node in _imports(_tree(importer), module_level_only=False):
            for target in _targets(importer, node):
                owner = _owner(target)
                if owner is None or owner == PACKAGE or _is_inside(importer, owner):
                    continue
                excused = {v for k, v in FRIENDS.items() if _is_inside(importer, k)}
                if owner not in excused:
                    bad.append(f"{importer} (line {node.lineno}): {target}")
    return sorted(set(bad))


# The algebra's layers in order (spinax._algebra's docstring): a module imports only from its
# own layer, the layers before it, and the shared top-level helper modules.
ALGEBRA_LAYERS = ["base", "conversions", "derived", "rotation"]
SHARED_HELPERS = {"spinax._components", "spinax._eigen", "spinax._math", "spinax._shapes"}


def _algebra_layer(module: str) -> int | None:
    parts = module.split(".")
    if parts[:2] != [PACKAGE, "_algebra"] or len(parts) < 3:
        return None
    return ALGEBRA_LAYERS.index(parts[2])


def test_the_algebra_imports_only_downwards():
    """No file of the algebra imports a later layer, the public modules, or anything above."""
    upward = []
    for importer, imported in _graph().items():
        layer = _algebra_layer(importer)
        if layer is None:
            continue
        for module in imported - SHARED_HELPERS - {f"{PACKAGE}._algebra"}:
            other = _algebra_layer(module)
            if other is None or other > layer:
                upward.append(f"{importer} -> {module}")
    assert not upward, "the algebra imports upwards:\n" + "\n".join(sorted(upward))


def test_the_package_is_found():
    assert f"{PACKAGE}.quaternion" in MODULES and len(MODULES) > 50


def test_no_import_cycles():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_reach_ins_into_private_modules():
    bad = _reach_ins()
    assert not bad, "private reach-ins:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("edges", "has_cycle"),
    [({"a": {"b"}, "b": {"c"}, "c": set()}, False), ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, True)],
)
def test_the_cycle_finder_finds_cycles(edges, has_cycle):
    found = _cycle(edges)
    assert (found is not None) == has_cycle
    if found:
        assert found[0] == found[-1] and all(b in edges[a] for a, b in itertools.pairwise(found))


# The rooms of spinax in layers (docs/architecture.md): a room imports only from its own layer
# and the layers above it. ``spinax`` itself (the lazy namespace) is above everything.
ROOM_LAYERS = [
    {"_shapes", "_math", "_components", "_eigen", "_tolerance", "_validation", "_atomic"},
    {"_algebra", "quaternion", "matrix", "euler"},
    {"models"},
    {"dynamics"},
    {"special", "exact"},
    {"solvers"},
    {"_integrate", "_stepper", "fit", "analysis"},
    {"io", "plot", "scenes", "bench", "cli", "__main__"},
]


def _room_layer(module: str) -> int:
    room = module.split(".")[1]
    return next(i for i, rooms in enumerate(ROOM_LAYERS) if room in rooms)


def test_the_rooms_import_only_from_their_layer_and_above():
    """Every import (lazy ones included) goes up the table of docs/architecture.md or across."""
    downward = []
    for importer in MODULES:
        if importer == PACKAGE:
            continue
        for node in _imports(_tree(importer), module_level_only=False):
            for target in _targets(importer, node):
                module = _module_of(target)
                if module != PACKAGE and _room_layer(module) > _room_layer(importer):
                    downward.append(f"{importer} -> {module}")
    assert not downward, "imports down the layers:\n" + "\n".join(sorted(set(downward)))
