"""The package's shape: no import cycle among its modules, and control/ holds laws only."""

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
