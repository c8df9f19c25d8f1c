"""The layers import one way: the rheology and the solvers know nothing of the flows, the
solvers nothing of the model, and the independent references nothing of the solvers."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "dilatancy"

FORBIDDEN = {
    "solvers": ("dilatancy.flows", "dilatancy.rheology", "dilatancy.solution"),
    "rheology": ("dilatancy.flows", "dilatancy.solvers", "dilatancy.solution"),
    "reference": ("dilatancy.solvers",),
}


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_a_layer_does_not_import_what_builds_on_it(layer):
    for path in (PACKAGE / layer).glob("*.py"):
        bad = [m for m in imports(path) if m.startswith(FORBIDDEN[layer])]
        assert not bad, f"{path.name} imports {bad}"
