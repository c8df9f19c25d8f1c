"""Command line: ``dilatancy plane-shear``, ``dilatancy figures``.

Every failure the user can cause (bad or missing option, value out of range, a solve
that does not converge) prints one line ``dilatancy: error: ...`` and exits non-zero,
without a traceback.
"""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from dilatancy import presets
from dilatancy.errors import DilatancyError, ParameterError
from dilatancy.flows.plane_shear import PlaneShear
from dilatancy.rheology.closures import NottJackson1992

__all__ = ["build_parser", "case_from_options", "main"]

EXIT_USAGE = 2
EXIT_FAILURE = 1


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are a single line (no usage block)."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message)


class _UsageError(Exception):
    pass


#: Plane-shear options: CLI name -> (type, help).  ``bool`` marks a flag.  The names are
#: the public interface (scripts and case files use them).
PLANE_SHEAR_OPTIONS: dict[str, tuple[type, str]] = {
    "gap": (float, "Couette gap W in d_p (> 0)"),
    "ell": (float, "non-local length ell in d_p (> 0; default 10)"),
    "slip": (float, "slip coefficient K (>= 0)"),
    "friction-ratio": (float, "wall friction ratio mu_w/mu, in (0, 1]"),
    "wall-phi": (float, "phi at the moving wall (without gravity also the default at the other)"),
    "base-phi": (float, "phi at the stationary wall (no-gravity case)"),
    "mean-phi": (float, "mean phi over the gap (no-gravity case)"),
    "mid-velocity": (float, "u(W/2)/u_w: the member of the no-gravity family (default 0.5)"),
    "gravity": (bool, "gravity along +y, with --normal-stress on the moving wall"),
    "normal-stress": (float, "normal stress N on the moving wall, rho_p g d_p (> 0)"),
    "base-at": (float, "y_b in d_p where the non-shearing base sits, in (0, W] (default W)"),
    "constant-phi": (bool, "hold phi uniform (incompressible comparison)"),
    "phi-min": (float, "phi_min of the closure (3.5) (default 0.50, inferred)"),
    "phi-max": (float, "phi_max of the closure (3.5) (default 0.63, inferred)"),
    "alpha": (float, "alpha of the closure (3.5) in rho_p g d_p (default 4e-7)"),
}
OUTPUT_OPTIONS: dict[str, tuple[type, str]] = {
    "points": (int, "output points, uniform in y from 0 to W inclusive (>= 2; default 201)"),
}
REQUIRED = ("gap", "slip", "friction-ratio")


def _field(option: str) -> str:
    return option.replace("-", "_")


def _add_options(parser: argparse.ArgumentParser, options: dict[str, tuple[type, str]]) -> None:
    for name, (kind, text) in options.items():
        if kind is bool:
            parser.add_argument(
                f"--{name}", action="store_const", const=True, default=None, help=text
            )
        else:
            parser.add_argument(f"--{name}", type=kind, default=None, metavar="X", help=text)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``dilatancy`` command."""
    parser = _OneLineParser(
        prog="dilatancy",
        description="Non-local critical-state model with dilatancy (Dsouza & Nott 2020).",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)

    ps = sub.add_parser("plane-shear", help="steady plane Couette flow, with or without gravity")
    _add_options(ps, PLANE_SHEAR_OPTIONS)
    _add_options(ps, OUTPUT_OPTIONS)
    ps.add_argument("--case", type=Path, metavar="FILE.toml", help="read options from TOML")
    ps.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help="profile file: .csv (plain) or .nc (NetCDF)",
    )

    fig = sub.add_parser("figures", help="the model curves of figures 2 and 3 of the paper")
    fig.add_argument("--output", type=Path, required=True, metavar="DIR")
    fig.add_argument(
        "--figure2-wall-phi",
        type=float,
        default=presets.FIGURE2_WALL_PHI,
        metavar="X",
        help="phi_0 = phi_1 for d_w = d_p in figure 2 "
        f"(not printed in the paper; default {presets.FIGURE2_WALL_PHI})",
    )
    fig.add_argument(
        "--figure2-half-wall-phi",
        type=float,
        default=presets.FIGURE2_HALF_WALL_PHI,
        metavar="X",
        help=f"phi_0 = phi_1 for d_w = d_p/2 in figure 2 (default {presets.FIGURE2_HALF_WALL_PHI})",
    )
    fig.add_argument(
        "--figure3-wall-phi",
        type=float,
        default=presets.FIGURE3_WALL_PHI,
        metavar="X",
        help=f"phi_0 in figure 3 (default {presets.FIGURE3_WALL_PHI})",
    )
    fig.add_argument("--points", type=int, default=201, metavar="N")
    return parser


def _read_case_file(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise ParameterError(f"--case: cannot read {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"--case: {path} is not valid TOML: {exc}") from None
    known = {**PLANE_SHEAR_OPTIONS, **OUTPUT_OPTIONS}
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key not in known:
            raise ParameterError(f"--case: unknown option {key!r} in {path}")
        kind = known[key][0]
        if kind is bool:
            if not isinstance(value, bool):
                raise ParameterError(f"--case: {key} must be true or false in {path}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"--case: {key} must be a number in {path}, got {value!r}")
        elif kind is int and not float(value).is_integer():
            raise ParameterError(f"--case: {key} must be an integer in {path}, got {value!r}")
        out[key] = kind(value)
    return out


def merged_options(args: argparse.Namespace) -> dict[str, Any]:
    """Options from ``--case`` overridden by those given on the command line."""
    options = _read_case_file(args.case) if getattr(args, "case", None) else {}
    for name in {**PLANE_SHEAR_OPTIONS, **OUTPUT_OPTIONS}:
        value = getattr(args, _field(name))
        if value is not None:
            options[name] = value
    return options


def case_from_options(options: dict[str, Any]) -> PlaneShear:
    """Build a :class:`PlaneShear` from CLI-named options (``"friction-ratio"`` etc.)."""
    for name in REQUIRED:
        if name not in options:
            raise ParameterError(f"missing required option --{name}")
    closure_args = {_field(k): options[k] for k in ("alpha", "phi-min", "phi-max") if k in options}
    closure = NottJackson1992(**closure_args)
    fields = {
        _field(k): v
        for k, v in options.items()
        if k in PLANE_SHEAR_OPTIONS and k not in ("alpha", "phi-min", "phi-max")
    }
    for flag in ("gravity", "constant-phi"):
        fields[_field(flag)] = bool(options.get(flag, False))
    return PlaneShear(closure=closure, **fields)


_OPTION_NAMES = {_field(k): f"--{k}" for k in {**PLANE_SHEAR_OPTIONS, **OUTPUT_OPTIONS}}
# Compound names (mean_phi) are renamed anywhere; one-word names (gap) only where they
# open the message, so that prose such as "without gravity" stays prose.
_COMPOUND_RE = re.compile(
    r"(?<![-\w])("
    + "|".join(sorted((n for n in _OPTION_NAMES if "_" in n), key=len, reverse=True))
    + r")\b"
)
_LEADING_RE = re.compile(r"^(" + "|".join(n for n in _OPTION_NAMES if "_" not in n) + r")\b")


def _cli_message(message: str) -> str:
    """Name parameters as their command-line options (``mean_phi`` -> ``--mean-phi``)."""
    message = _COMPOUND_RE.sub(lambda m: _OPTION_NAMES[m.group(1)], message)
    message = _LEADING_RE.sub(lambda m: _OPTION_NAMES[m.group(1)], message)
    return message.replace("\n", " ")


def _plane_shear(args: argparse.Namespace) -> None:
    from dilatancy.simulation import solve_plane_shear

    options = merged_options(args)
    points = options.get("points", 201)
    if points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {points!r}")
    case = case_from_options(options)
    solution = solve_plane_shear(case)
    path = solution.write(args.output, points=points)
    print(f"wrote {path}")


def _figures(args: argparse.Namespace) -> None:
    from dilatancy.figures import write_figures

    for name in ("figure2_wall_phi", "figure2_half_wall_phi", "figure3_wall_phi"):
        NottJackson1992().check_volume_fraction(getattr(args, name), name)
    if args.points < 2:
        raise ParameterError(f"points must be an integer >= 2, got {args.points!r}")
    for path in write_figures(
        args.output,
        args.figure2_wall_phi,
        args.figure2_half_wall_phi,
        args.figure3_wall_phi,
        args.points,
    ):
        print(f"wrote {path}")


COMMANDS = {"plane-shear": _plane_shear, "figures": _figures}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``dilatancy`` console script; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"dilatancy: error: {_cli_message(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    try:
        COMMANDS[args.command](args)
    except DilatancyError as exc:
        print(f"dilatancy: error: {_cli_message(str(exc))}", file=sys.stderr)
        return EXIT_FAILURE
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
