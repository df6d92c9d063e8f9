"""The package's shape, as docs/architecture.md states it: OpenGL only in the GL
layer, imports only downward through the layers, no import cycle, and a README
layout section that matches the tree. Read from the source with ``ast`` (every
import, including the ones inside functions), so nothing is imported to check."""

from __future__ import annotations

import ast
import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "renderer"

# Each sub-package's layer; a module may import its own sub-package and the layers below it.
LAYERS = {
    "errors": 0,
    "math": 1, "io": 1,
    "scene": 2,
    "loaders": 3, "controls": 3,
    "gl": 4,
    "render": 5,
    "viewer": 6,
    "web": 7,
    "cli": 8,
}
GL_MODULES = ("moderngl", "glcontext", "glfw", "ctypes", "OpenGL")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


@functools.lru_cache(maxsize=None)  # each file is parsed once for all the tests (the files do not change)
def imports_of(name: str) -> tuple[tuple[str, int], ...]:
    """(imported module, line) for every import statement in module ``name``:
    absolute names as written; relative ones resolved; ``from pkg import mod``
    as ``pkg.mod`` when ``mod`` is a module of ours."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in MODULES]
            out += [(s, node.lineno) for s in subs] or [(target, node.lineno)]
    return tuple(out)


def internal_graph() -> dict[str, set[str]]:
    graph = {}
    for name in MODULES:
        graph[name] = {target for target, _ in imports_of(name) if target in MODULES and target != name}
    return graph


def layer(name: str) -> tuple[str, int] | None:
    parts = name.split(".")
    if len(parts) < 2:
        return None  # renderer/__init__.py: the public face, may import anything
    sub = parts[1]
    if sub == "__main__":
        return None
    return sub, LAYERS[sub]


def test_every_module_has_a_layer():
    for name in MODULES:
        parts = name.split(".")
        if len(parts) >= 2 and parts[1] != "__main__":
            assert parts[1] in LAYERS, f"{name}: sub-package {parts[1]!r} has no layer in docs/architecture.md"


def test_only_the_gl_layer_touches_opengl():
    offenders = []
    for name in MODULES:
        if name.startswith("renderer.gl.") or name == "renderer.gl":
            continue
        for target, line in imports_of(name):
            if target.split(".")[0] in GL_MODULES:
                offenders.append(f"{MODULES[name].relative_to(REPO)}:{line}: imports {target}")
    assert not offenders, "OpenGL (moderngl, glcontext, glfw, ctypes) outside renderer/gl/:\n" + "\n".join(offenders)


def test_imports_go_only_downward():
    offenders = []
    for name in MODULES:
        here = layer(name)
        if here is None:
            continue
        for target, line in imports_of(name):
            if target not in MODULES:
                continue
            there = layer(target)
            if there is None:
                offenders.append(f"{name}:{line} imports the top-level package {target}")
            elif there[0] != here[0] and there[1] >= here[1]:
                offenders.append(f"{name} (layer {here[1]}) :{line} imports {target} (layer {there[1]})")
    assert not offenders, "\n".join(offenders)


def test_no_import_cycle():
    graph = internal_graph()
    # Tarjan's strongly connected components; any component of more than one module is a cycle.
    index, low, on_stack, stack, cycles = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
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
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10000))
    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_checks_see_real_imports():
    """The checks above would pass vacuously if the import reader found nothing."""
    assert any(t == "moderngl" for t, _ in imports_of("renderer.gl.draw"))
    assert any(t == "glfw" for t, _ in imports_of("renderer.gl.window"))
    assert "renderer.gl.draw" in internal_graph()["renderer.render.frame_renderer"]
    assert "renderer.scene.graph" in internal_graph()["renderer.scene.framing"]


def test_documented_attributes_after_import_renderer():
    code = ("import sys, renderer; renderer.stereo; renderer.PngWriter; renderer.png_writer; "
            "from renderer import OffscreenRenderer, load_scene, save_png; "
            "import renderer.viewer, renderer.cli; "
            "print(sorted(m for m in ('moderngl', 'glfw', 'glcontext') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 0, res.stderr
    # the command line and the viewer's key table (for `renderer view --help`) never load GLFW
    assert "glfw" not in res.stdout


def test_import_renderer_loads_no_opengl():
    code = "import sys, renderer; print(sorted(m for m in ('moderngl', 'glfw', 'glcontext') if m in sys.modules))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def readme_layout() -> set[str]:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    m = re.search(r"^## Layout\n(.*?)(?:^## |\Z)", text, flags=re.S | re.M)
    assert m, "README.md has no '## Layout' section"
    block = re.search(r"```text\n(.*?)```", m.group(1), flags=re.S)
    assert block, "the Layout section has no ```text tree"
    listed, folder = set(), None
    for line in block.group(1).splitlines():
        entry = line.split("#")[0].rstrip()
        if not entry.strip():
            continue
        depth = (len(entry) - len(entry.lstrip())) // 2
        names = entry.split()
        if depth == 0:
            folder = names[0].rstrip("/")
            listed.add(folder + "/")
        else:
            for n in names:
                listed.add(f"{folder}/{n}")
    return listed


def test_readme_layout_matches_the_tree():
    listed = readme_layout()
    actual = {"renderer/"}
    for path in MODULES.values():
        rel = path.relative_to(PACKAGE)
        if len(rel.parts) == 1:
            actual.add(f"renderer/{rel.name}")
        else:
            actual.add(f"renderer/{rel.parts[0]}/")
            actual.add(f"renderer/{rel.parts[0]}/{'/'.join(rel.parts[1:])}")
    listed_package = {e for e in listed if e.startswith("renderer/")}
    assert listed_package == actual, (f"in the tree, not in README: {sorted(actual - listed_package)}; "
                                      f"in README, not in the tree: {sorted(listed_package - actual)}")


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n.count(".") == 1 and MODULES[n].name == "__init__.py"))
def test_every_sub_package_is_in_the_architecture_doc(name):
    doc = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert f"renderer/{name.split('.')[1]}/" in doc
