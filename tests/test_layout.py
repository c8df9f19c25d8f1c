"""The layers import one way: the rheology and the solvers know nothing of the flows, the
solvers nothing of the model, and the independent references nothing of the solvers."""

import ast
import re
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


def test_the_library_imports_neither_the_command_line_nor_the_dem():
    """The command line (``cli/``) sits on top: no module below it imports it; and the
    model's code needs no DEM (``dem/`` is imported only by ``cli/`` and by itself)."""
    for path in PACKAGE.rglob("*.py"):
        part = path.relative_to(PACKAGE).parts[0]
        if part == "cli":
            continue
        names = imports(path)
        assert not [m for m in names if m.startswith("dilatancy.cli")], path.name
        if part != "dem":
            assert not [m for m in names if m.startswith("dilatancy.dem")], path.name


def test_the_command_line_starts_without_numpy():
    """``dilatancy --version`` and ``--help`` import no numpy: the subcommands' modules are
    imported when one runs (the time is measured by ``make bench``)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from dilatancy.cli import main\n"
        "try:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('numpy', 'scipy', 'xarray', 'matplotlib', 'lammps', 'ngsolve', 'netgen')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_the_console_script_entry_stays_the_function_after_a_command_ran():
    """``dilatancy.cli.main`` is the entry point: no submodule of that name may shadow it
    once a command has imported the command line's modules."""
    import dilatancy.cli
    from dilatancy.cli import main

    assert main(["figures", "--points", "1", "--output", "x"]) == 1  # loads cli.program
    assert callable(dilatancy.cli.main) and dilatancy.cli.main is main
    from dilatancy.cli import main as again

    assert callable(again)


def test_only_the_finite_element_package_imports_ngsolve():
    """NGSolve is an optional extra (``dilatancy[fem]``): only ``fem/`` imports it (inside
    the functions that solve, so that a case is built without it)."""
    for path in PACKAGE.rglob("*.py"):
        if path.relative_to(PACKAGE).parts[0] == "fem":
            continue
        names = imports(path)
        assert not [m for m in names if m.split(".")[0] in ("ngsolve", "netgen")], path.name


@pytest.mark.parametrize("module", ["fitting.py", "compare.py", "models.py", "sweep.py"])
def test_fits_comparisons_and_sweeps_name_no_flow(module):
    """What a flow means to a fit, a comparison, a sweep or the rate-dependent models is
    declared in its registry entry (flows/registry.py): these modules compare no flow's
    name (a default argument aside), so that a new flow is one file."""
    from dilatancy.flows.registry import FLOWS

    tree = ast.parse((PACKAGE / module).read_text())
    named = [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Compare)
        for side in [node.left, *node.comparators]
        if isinstance(side, ast.Constant) and side.value in FLOWS
    ]
    assert not named, f"{module} compares a flow's name on lines {named}"


def test_the_library_spells_no_option_of_the_command_line():
    """Below cli/ a parameter has its Python name only: no ``--option`` in a message or a
    help text, and no option dictionary keyed by ``friction-ratio``; the command line alone
    spells options (cli/arguments.py ``option``, cli/messages.py).  Docstrings and the
    SLURM header of an exported DEM job are not option spellings."""
    from dilatancy.cli.messages import _option_names
    from dilatancy.models import MODELS

    # A model's name ("constant-phi") is a name, not an option.
    hyphenated = {name.replace("_", "-") for name in _option_names() if "_" in name} - set(MODELS)
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if "cli" in path.relative_to(PACKAGE).parts:
            continue
        tree = ast.parse(path.read_text())
        docstrings = {
            id(node.body[0].value)
            for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef))
            and node.body
            and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)
        }
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Constant) and isinstance(node.value, str)):
                continue
            if id(node) in docstrings or "#SBATCH" in node.value:
                continue
            text = node.value
            if re.search(r"(?<![\w-])--[a-z]", text) or text in hyphenated:
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}: {text[:60]!r}")
    assert not found, "option spellings below cli/:\n" + "\n".join(found)
