"""The house rules: one direction of dependency, no import circles (issue 19).

Every import in the installed ``tamgen`` namespace is read from the source
(also those inside functions and ``if TYPE_CHECKING:`` blocks: a dependency is
a dependency, whenever it is paid) and checked against the layers the
README's "Architecture" section draws, from the top:

    tamgen.cli                                   the command line
    tamgen.author                                the live authoring server
    tamgen.render.app                            window, turntables, scenes from options
    tamgen.render.svg | .web | .gltf             writers that draw a scene
    tamgen.render (the rest)                     the previewer
    tamgen (the rest), tamgen.shaders            the core

A module may import its own layer and the layers below it, never above; the
writers do not import each other.  Inside the previewer the same holds for its
packages (scene > materials > lines, surface > mesh, gl > its base modules).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {"tamgen": "tamgen", "render": "tamgen.render", "shaders": "tamgen.shaders"}

# Highest first.  A module belongs to the first entry whose prefix it has.
LAYERS = [
    ("command line", ("tamgen.cli",)),
    ("authoring server", ("tamgen.author",)),
    ("application", ("tamgen.render.app",)),
    ("scene writers", ("tamgen.render.svg", "tamgen.render.web", "tamgen.render.gltf")),
    ("previewer", ("tamgen.render",)),
    ("core", ("tamgen",)),
]
# Inside the previewer (the "previewer" layer above), highest first.
PREVIEWER = [
    ("scene", ("tamgen.render.scene", "tamgen.render")),
    ("materials", ("tamgen.render.materials",)),
    ("lines and surface", ("tamgen.render.lines", "tamgen.render.surface")),
    ("mesh and GL", ("tamgen.render.mesh", "tamgen.render.gl")),
    ("previewer base", ("tamgen.render.errors", "tamgen.render.colors",
                        "tamgen.render.settings", "tamgen.render.camera")),
]
WRITERS = ("tamgen.render.svg", "tamgen.render.web", "tamgen.render.gltf")


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    base = FOLDERS[parts[0]].split(".")
    rest = parts[1:]
    if rest and rest[-1] == "__init__":
        rest = rest[:-1]
    return ".".join(base + rest)


def _sources() -> dict[str, Path]:
    found = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            found[_module_name(path)] = path
    return found


SOURCES = _sources()


def _imports(module: str, path: Path) -> set[str]:
    """The tamgen modules ``module`` imports (a package's submodule when that is what is named)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            targets = [f"{origin}.{a.name}" if f"{origin}.{a.name}" in SOURCES else origin
                       for a in node.names]
        else:
            continue
        for target in targets:
            # The nearest module that exists: "tamgen.render.camera.view_setup" -> camera.
            while target and target not in SOURCES:
                target = target.rpartition(".")[0]
            if target and target != module:
                found.add(target)
    return found


GRAPH = {module: _imports(module, path) for module, path in SOURCES.items()}


def _rank(module: str, layers) -> tuple[int, str]:
    for i, (name, prefixes) in enumerate(layers):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i, name
    return len(layers), "outside"


def test_the_graph_is_read():
    # Guards the checks below: a reader that found no imports would pass them all.
    assert len(SOURCES) > 100
    assert "tamgen.render.mesh.meshes" in GRAPH["tamgen.render.scene"]
    assert "tamgen.pack" in GRAPH["tamgen.render.materials.sketch"]  # inside a function


def test_no_module_imports_a_layer_above_its_own():
    wrong = []
    for module, targets in GRAPH.items():
        rank, layer = _rank(module, LAYERS)
        for target in targets:
            target_rank, target_layer = _rank(target, LAYERS)
            if target_rank < rank:
                wrong.append(f"{module} ({layer}) imports {target} ({target_layer})")
    assert not wrong, "imports against the layers:\n" + "\n".join(sorted(wrong))


def test_the_previewer_packages_import_downwards():
    wrong = []
    for module, targets in GRAPH.items():
        if _rank(module, LAYERS)[1] != "previewer":
            continue
        rank, layer = _rank(module, PREVIEWER)
        for target in targets:
            if _rank(target, LAYERS)[1] != "previewer":
                continue
            target_rank, target_layer = _rank(target, PREVIEWER)
            if target_rank < rank:
                wrong.append(f"{module} ({layer}) imports {target} ({target_layer})")
    assert not wrong, "imports against the previewer's layers:\n" + "\n".join(sorted(wrong))


def test_the_scene_writers_do_not_import_each_other():
    wrong = [f"{m} imports {t}" for m, targets in GRAPH.items() for t in targets
             for a in WRITERS for b in WRITERS
             if a != b and (m == a or m.startswith(a + ".")) and (t == b or t.startswith(b + "."))]
    assert not wrong, "\n".join(wrong)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(node: str) -> None:
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_there_are_no_import_circles():
    # A package's __init__ importing its own submodules to re-export them is not a
    # circle with a submodule that imports a sibling through the package path.
    graph = {m: {t for t in targets if not m.startswith(t + ".")} for m, targets in GRAPH.items()}
    circles = _cycles(graph)
    assert not circles, "import circles:\n" + "\n".join(" <-> ".join(c) for c in circles)


@pytest.mark.parametrize("circle", [
    {"tamgen.a": {"tamgen.b"}, "tamgen.b": {"tamgen.a"}},
    {"tamgen.a": {"tamgen.b"}, "tamgen.b": {"tamgen.c"}, "tamgen.c": {"tamgen.a"}},
])
def test_the_circle_finder_finds_circles(circle):
    assert _cycles(circle)
