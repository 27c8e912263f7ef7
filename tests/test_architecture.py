"""The package's shape: no import cycle among its modules, every import points down the layers,
and control/ holds laws only."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "trimule_mj"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_time_imports(path: Path) -> set[str]:
    """The trimule_mj modules ``path`` names at module level, in ``if TYPE_CHECKING:`` blocks
    too (a cycle of types is a cycle of design); imports inside functions run later, on use."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.If):
                visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.startswith("trimule_mj"))
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("trimule_mj"):
                assert node.module is not None
                found.add(node.module)
                for a in node.names:  # "from trimule_mj.sim import ticks" imports a module
                    name = f"{node.module}.{a.name}"
                    if (SRC / name.replace(".", "/")).with_suffix(".py").is_file():
                        found.add(name)

    visit(tree.body)
    return found


def graph() -> dict[str, set[str]]:
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {
        name: {m for m in import_time_imports(p) if m in modules and m != name}
        for name, p in modules.items()
    }


def test_no_import_cycle() -> None:
    edges = graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def walk(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                walk(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            walk(node)
    assert len(edges) > 60  # the walk saw the package


def test_control_holds_laws_only() -> None:
    """Nothing in control/ imports MuJoCo or the plant side: the tick's plant side is sim's."""
    for path in (PACKAGE / "control").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "import mujoco" not in text or path.name == "design.py", path
        assert "trimule_mj.sim" not in import_time_imports(path), path


LAYERS = (
    "foundation",
    "parameters",
    "model",
    "plant",
    "path",
    "control",
    "sim",
    "record",
    "face",
    "experiments",
    "cli",
)
"""The layers, lowest first: README's "Where things are" and docs/architecture.md
(parameters -> model -> plant -> path -> control -> sim -> record -> experiments), with the
shared helpers below them all, the package's face (``tm.*``, which composes every layer up to
record) above record, and the command line over everything."""

LAYER_OF = {
    # The shared helpers every layer may import; each imports none of the layers above.
    "errors": "foundation",
    "names": "foundation",
    "layout": "foundation",
    "lazy": "foundation",
    "jit": "foundation",
    "tomlfile": "foundation",
    "signals": "foundation",
    "outputs": "foundation",
    "argtypes": "foundation",
    "plotting": "foundation",
    "parameters": "parameters",
    "model": "model",
    "plant": "plant",
    "path": "path",
    "control": "control",
    "sim": "sim",
    "record": "record",
    "": "face",  # trimule_mj/__init__.py
    "api": "face",
    "envs": "experiments",
    "experiments": "experiments",
    "cli": "cli",
    "cli_parser": "cli",
}
"""Each top-level module or subpackage of ``trimule_mj`` -> its layer (a new one must be
placed here)."""

ALLOWED_UPWARD: dict[tuple[str, str], str] = {}
"""(importer, imported) -> why an import from a higher layer is right; empty: none is."""


def layer(module: str) -> str:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else ""
    assert top in LAYER_OF, f"{module}: place trimule_mj.{top} in a layer (LAYER_OF)"
    return LAYER_OF[top]


def every_import(path: Path, modules: set[str]) -> list[tuple[str, int]]:
    """Every trimule_mj module ``path`` imports, anywhere: at module level, in ``if
    TYPE_CHECKING:`` blocks and inside functions, with the line. ``from a import b`` names the
    module ``a.b`` if there is one, else ``a``."""
    found: list[tuple[str, int]] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: a relative import"
            names = [
                f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                for a in node.names
                if node.module
            ]
        else:
            continue
        found += [(n, node.lineno) for n in names if n.split(".")[0] == "trimule_mj"]
    return found


def test_every_import_points_down_the_layers() -> None:
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    upward = []
    for name, path in sorted(modules.items()):
        for imported, line in every_import(path, set(modules)):
            assert imported in modules, f"{path}:{line}: {imported} is not a module"
            if LAYERS.index(layer(imported)) > LAYERS.index(layer(name)):
                if (name, imported) not in ALLOWED_UPWARD:
                    upward.append(f"{path.relative_to(SRC)}:{line}: {layer(name)} -> {imported}")
    assert not upward, "imports from a higher layer:\n" + "\n".join(upward)
    assert len(modules) > 60  # the walk saw the package


def test_the_package_face_reads_only_the_lowest_layer_at_import() -> None:
    """Importing any module runs ``trimule_mj/__init__.py`` first: what it imports at module
    level, every module of every layer loads."""
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    at_import = {n.module for n in tree.body if isinstance(n, ast.ImportFrom)} | {
        a.name for n in tree.body if isinstance(n, ast.Import) for a in n.names
    }
    package = {m for m in at_import if m and m.startswith("trimule_mj")}
    assert package and {layer(m) for m in package} == {"foundation"}, package
