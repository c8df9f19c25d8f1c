"""``dilatancy sweep``: a flow over a grid of parameters, summarised in one file."""

from __future__ import annotations

import argparse
from pathlib import Path

from dilatancy.cli.arguments import add_flow_option, add_options, all_flow_options, model_options
from dilatancy.errors import ParameterError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """``--flow``, every flow's and model's options as values or ranges, ``--workers``."""
    add_flow_option(parser)
    add_options(parser, all_flow_options(), values_as_text=True)
    add_options(parser, model_options(), values_as_text=True)
    parser.add_argument("--case", type=Path, metavar="FILE.toml", help="fixed options from TOML")
    parser.add_argument(
        "--workers", type=int, default=None, metavar="N", help="processes (default: all cores)"
    )
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FILE",
        help="summary: .nc (parameters as dimensions) or .csv (a row per case) (required)",
    )


def run(args: argparse.Namespace) -> None:
    """Check every swept value, run the grid, write the summary."""
    from dilatancy.io import check_output_file
    from dilatancy.models import model_spec, rate_model_inputs
    from dilatancy.options import case_from_options, read_case_file
    from dilatancy.sweep import (
        SWEEP_FORMATS,
        SweepProgress,
        check_swept_values,
        parse_values,
        run_sweep,
        write_sweep,
    )

    fixed = read_case_file(args.case, args.flow) if args.case else {}
    axes = {}
    for name, (kind, _) in {**all_flow_options(), **model_options()}.items():
        value = getattr(args, name, None)
        if value is None:
            continue
        if kind is bool:
            fixed[name] = True
            continue
        if kind is str:
            fixed[name] = value
            continue
        values = parse_values(name, value)
        if values.size == 1 and ":" not in value:
            fixed[name] = float(values[0])
        else:
            fixed.pop(name, None)
            axes[name] = values
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {args.workers}")
    check_output_file(args.output, SWEEP_FORMATS)
    # The options (those of another flow or model) and every swept value are checked
    # before the grid: a value that no combination of the others makes valid is an input
    # error, not a case of the sweep.
    spec = model_spec(fixed.get("model", "dsouza-nott"))
    options = dict(fixed)
    if not spec.rate_dependent:
        options.pop("model", None)
        if spec.name == "constant-phi":
            options["constant_phi"] = True

    def check(case: dict) -> None:
        if spec.rate_dependent:
            rate_model_inputs(case, args.flow)
        else:
            case_from_options(case, args.flow)

    check_swept_values(options, axes, check)
    bar = SweepProgress()
    try:
        ds = run_sweep(fixed, axes, workers=args.workers, progress=bar, flow=args.flow)
    finally:
        bar.finish()
    write_sweep(ds, args.output)
    failed = ds.attrs["failed"]
    print(f"wrote {args.output}: {ds.attrs['cases']} cases, {failed} failed (see status)")
