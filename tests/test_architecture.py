"""The package's layering: lower layers never import higher ones, and no two subpackages import each other.

Every ``import`` in the package counts, including the ones inside functions (a lazy import is still
a dependency). Built-in tasks are found by module *name* (``tasks.registry.BUILTIN_PROVIDERS``),
which is how the bottom layer reaches the envs that declare them without importing them.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "torchrl_rlingua"

#: Bottom to top. A component may import its own layer's peers only where listed in PEERS.
LAYERS = [
    {"layouts", "sandbox", "data", "averaging", "plotting", "atomic_files"},
    {"tasks"},
    {"envs", "models", "objectives", "evaluation"},
    {"controllers"},
    {"collectors", "llm"},
    {"train"},
    {"results"},
    {"cli"},
    {"__main__"},
]


def component_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if parts[0] == "torchrl_rlingua" and len(parts) > 1 else None


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path) -> set[str]:
    """Absolute names of the package modules ``path`` imports anywhere in its body."""
    tree = ast.parse(path.read_text())
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.add(name)
            out.update(f"{name}.{alias.name}" for alias in node.names)
    return {m for m in out if m.startswith("torchrl_rlingua")}


def dependency_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        source = component_of(module_name(path)) or "__init__"
        deps = {component_of(m) for m in imported_modules(path)} - {None, source}
        graph.setdefault(source, set()).update(d for d in deps if (PACKAGE / d).exists() or (PACKAGE / f"{d}.py").exists())
    return graph


def layer_of(component: str) -> int:
    for i, layer in enumerate(LAYERS):
        if component in layer:
            return i
    raise AssertionError(f"component {component!r} is in no layer of tests/test_architecture.py: add it")


def test_every_component_has_a_layer():
    for component in dependency_graph():
        if component != "__init__":
            layer_of(component)


def test_lower_layers_never_import_higher_ones():
    graph = dependency_graph()
    wrong = [f"{src} (layer {layer_of(src)}) imports {dst} (layer {layer_of(dst)})"
             for src, deps in graph.items() if src != "__init__" for dst in deps if layer_of(dst) >= layer_of(src)]
    assert not wrong, "\n".join(sorted(wrong))


def test_no_import_cycles_between_subpackages():
    graph = {k: v for k, v in dependency_graph().items() if k != "__init__"}
    state: dict[str, int] = {}

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path + [node, nxt]))
            if nxt not in state:
                visit(nxt, path + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_the_checker_sees_a_lazy_upward_import(tmp_path):
    """The test can fail: a function-level import of a higher layer is found."""
    probe = PACKAGE / "envs" / "_probe_for_architecture_test.py"
    probe.write_text("def f():\n    from ..llm import tasks\n    return tasks\n")
    try:
        with pytest.raises(AssertionError, match="envs .* imports llm"):
            test_lower_layers_never_import_higher_ones()
    finally:
        probe.unlink()


def test_envs_import_nothing_from_controllers_llm_collectors_or_objectives():
    assert not dependency_graph()["envs"] & {"controllers", "llm", "collectors", "objectives"}
