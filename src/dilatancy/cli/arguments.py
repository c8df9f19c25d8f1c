"""How the command line spells options: one ``--name`` per public option, the options
shared by the flow commands, and the checks of what argparse cannot check."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dilatancy.errors import ParameterError
from dilatancy.flows.registry import flow, flow_names
from dilatancy.parameters import MAX_POINTS, OUTPUT_OPTIONS

__all__ = [
    "MAX_POINTS",
    "add_flow_option",
    "add_input_options",
    "add_options",
    "add_profile_arguments",
    "add_run_options",
    "all_flow_options",
    "check_points",
    "input_overrides",
    "merged_options",
    "model_options",
    "option",
    "require_matplotlib",
]


def option(name: str) -> str:
    """The command line's spelling of the parameter ``name`` (``friction_ratio`` ->
    ``--friction-ratio``): the one place where an option is spelled."""
    return "--" + name.replace("_", "-")


def add_options(
    parser: argparse.ArgumentParser,
    options: dict[str, tuple[type, str]],
    values_as_text: bool = False,
    required: Sequence[str] = (),
) -> None:
    """One ``--name`` per option; ``values_as_text`` keeps numbers as text (sweep ranges);
    the help of the ``required`` ones says so."""
    for name, (kind, text) in options.items():
        if name in required:
            text = f"{text} (required, here or in --case)"
        if kind is bool:
            parser.add_argument(
                option(name), action="store_const", const=True, default=None, help=text
            )
        elif kind is str:
            metavar = {"model": "NAME", "oscillate": "A,T", "initial_phi": "X|FILE"}.get(
                name, "FILE"
            )
            parser.add_argument(option(name), default=None, metavar=metavar, help=text)
        elif values_as_text:
            parser.add_argument(
                option(name),
                default=None,
                metavar="X|A:B:N|A,B,..",
                help=f"{text}; A:B:N is N values from A to B (at most 10^6 cases in all)",
            )
        else:
            parser.add_argument(option(name), type=kind, default=None, metavar="X", help=text)


def all_flow_options() -> dict[str, tuple[type, str]]:
    """Every option of every flow (sweep, fit and compare take the flow as ``--flow``);
    where flows mean different things by one name, the help says each."""
    declared = {name: flow(name).options for name in flow_names()}
    out: dict[str, tuple[type, str]] = {}
    for option in {k: None for options in declared.values() for k in options}:
        texts = {
            name: options[option][1] for name, options in declared.items() if option in options
        }
        kind = next(options[option][0] for options in declared.values() if option in options)
        if len(set(texts.values())) == 1:
            text = next(iter(texts.values()))
            if len(texts) < len(declared):
                text = f"{text} ({', '.join(texts)} only)"
        else:
            text = "; ".join(f"{name}: {t}" for name, t in texts.items())
        out[option] = (kind, text)
    return out


def model_options() -> dict[str, tuple[type, str]]:
    """``--model`` and the rate-dependent models' options."""
    from dilatancy.models import MODEL_OPTIONS

    return MODEL_OPTIONS


def add_flow_option(parser: argparse.ArgumentParser) -> None:
    """``--flow NAME``: any flow of the registry."""
    parser.add_argument(
        "--flow",
        choices=list(flow_names()),
        default="plane-shear",
        help="the flow (default plane-shear); it takes the options of its own command, and "
        "needs those that command requires",
    )


def add_profile_arguments(parser: argparse.ArgumentParser) -> None:
    """The measured profile, ``--flow`` and every flow's options (``fit``, ``compare``)."""
    parser.add_argument(
        "profile",
        type=Path,
        metavar="PROFILE.csv",
        help="columns y,u [,phi,u_err,phi_err] (the flow's coordinate: r in annular shear)",
    )
    add_flow_option(parser)
    add_options(parser, all_flow_options())


def add_input_options(
    parser: argparse.ArgumentParser, kind: type, help_texts: dict[str, str]
) -> None:
    """One ``--name`` per field of the dataclass ``kind`` that has a help text: flags for
    booleans, comma-separated lists for tuples, numbers otherwise."""
    from dataclasses import fields

    for f in fields(kind):
        if f.name not in help_texts:
            continue
        name, text = option(f.name), help_texts[f.name]
        if f.type in ("bool", bool):
            parser.add_argument(name, action="store_const", const=True, default=None, help=text)
        elif str(f.type).startswith("tuple"):
            parser.add_argument(name, default=None, metavar="A,B,..", help=text)
        else:
            number = int if f.type in ("int", int) else float
            parser.add_argument(name, type=number, default=None, metavar="X", help=text)


def input_overrides(
    args: argparse.Namespace, kind: type, help_texts: dict[str, str]
) -> dict[str, Any]:
    """The fields of ``kind`` given on the command line (lists parsed)."""
    from dataclasses import fields

    overrides: dict[str, Any] = {}
    for f in fields(kind):
        value = getattr(args, f.name, None) if f.name in help_texts else None
        if value is None:
            continue
        if str(f.type).startswith("tuple"):
            value = _number_list(f.name, value)
        overrides[f.name] = value
    return overrides


def _number_list(name: str, text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(
            f"{option(name)} must be numbers separated by commas, got {text!r}"
        ) from None
    if not values:
        raise ParameterError(f"{option(name)} needs at least one value")
    return values


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """``--np``, ``--resume`` and ``--export`` of the DEM flow commands."""
    parser.add_argument("--np", type=int, default=1, metavar="N", help="MPI ranks (default 1)")
    parser.add_argument("--resume", action="store_true", help="continue a killed run in --output")
    parser.add_argument(
        "--export",
        type=Path,
        default=None,
        metavar="DIR",
        help="write the LAMMPS deck and a SLURM job script instead of running",
    )


def merged_options(args: argparse.Namespace, flow_name: str = "plane-shear") -> dict[str, Any]:
    """Options from ``--case`` overridden by those given on the command line (any flow's
    options: :func:`~dilatancy.options.case_from_options` refuses those of another flow)."""
    from dilatancy.options import read_case_file

    options = read_case_file(args.case, flow_name) if getattr(args, "case", None) else {}
    for name in {**all_flow_options(), **model_options(), **OUTPUT_OPTIONS}:
        value = getattr(args, name, None)
        if value is not None:
            options[name] = value
    return options


def check_points(points: int) -> int:
    """``--points`` in ``[2, MAX_POINTS]``."""
    if not 2 <= points <= MAX_POINTS:
        raise ParameterError(f"--points must be an integer in [2, {MAX_POINTS}], got {points!r}")
    return points


def require_matplotlib(command: str) -> None:
    """Refuse a command that draws a figure when matplotlib is not installed."""
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise ParameterError(
            f"{command} draws a figure and needs matplotlib: pip install -e '.[plot]' "
            "in the dilatancy clone"
        )
