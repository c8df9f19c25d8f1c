"""``dilatancy fit``: fit a flow's parameters (any model) to a measured profile."""

from __future__ import annotations

import argparse
from pathlib import Path

from dilatancy.cli.arguments import (
    add_options,
    add_profile_arguments,
    merged_options,
    model_options,
    require_matplotlib,
)
from dilatancy.errors import ParameterError
from dilatancy.parameters import parameter_name

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser, name: str) -> None:
    """The profile, ``--flow``, every flow's and model's options, ``--free``, outputs."""
    add_profile_arguments(parser)
    add_options(parser, model_options())
    parser.add_argument("--case", type=Path, metavar="FILE.toml", help="options from TOML")
    parser.add_argument(
        "--free",
        required=True,
        metavar="A,B,..",
        help="options to fit, e.g. slip,friction-ratio[,wall-phi,mid-velocity] (required; "
        "friction_ratio spelling accepted)",
    )
    parser.add_argument(
        "--bin-width",
        type=float,
        default=None,
        metavar="W",
        help="compare with the model averaged over bins of width W (d_p) centred "
        "on the data's y, as DEM profiles are (default: point values)",
    )
    parser.add_argument(
        "--output",
        type=Path,
        required=True,
        metavar="FIT.json",
        help="fit report: values, errors, correlation, chi2 (JSON; required)",
    )
    parser.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="FIT.png|.pdf|.svg",
        help="plot of data and fit, in the format of its suffix (default: the output name "
        "with .png)",
    )


def run(args: argparse.Namespace) -> None:
    """Fit, draw the fit, write the report."""
    import numpy as np

    from dilatancy.conventions import provenance
    from dilatancy.fitting import fit_profile, fit_rate_profile, read_profile
    from dilatancy.flows.registry import flow
    from dilatancy.io import check_output_file, profile_dimension, write_json
    from dilatancy.models import model_spec
    from dilatancy.plotting import FIGURE_FORMATS, fit_subtitle, plot_fit, save_figure

    options = merged_options(args, args.flow)
    spec = model_spec(options.get("model", "dsouza-nott"))
    check_output_file(args.output, {".json": "json"})
    plot = args.plot or args.output.with_suffix(".png")
    check_output_file(plot, FIGURE_FORMATS, "--plot")
    require_matplotlib("fit")
    coordinate = flow(args.flow).coordinate
    data = read_profile(args.profile, coordinate)
    free = [parameter_name(name) for name in args.free.split(",") if name.strip()]
    if not free:
        raise ParameterError("--free names no parameter")
    if spec.rate_dependent:
        result = fit_rate_profile(data, options, free, bin_width=args.bin_width, flow=args.flow)
    else:
        options.pop("model", None)
        if spec.name == "constant-phi":
            options["constant_phi"] = True
        result = fit_profile(data, options, free, bin_width=args.bin_width, flow=args.flow)
    settings = {
        "profile": str(args.profile),
        "flow": args.flow,
        "model": spec.name,
        "free": free,
        "bin_width": args.bin_width,
    }
    # Every input: the fit's settings, and the model's inputs at the optimum (free ones
    # at their fitted values, the fixed ones given or by default).
    inputs = {**settings, **result.fixed, **result.values}
    report = {"provenance": provenance("fit_profile", inputs), **result.to_json(), **settings}

    span = result.solution.loading.domain if spec.rate_dependent else result.solution.span
    model = dict(result.solution.fields(np.linspace(*span, 401)))
    if "phi" not in model and "mean_phi" in options:  # a model with phi uniform
        model["phi"] = np.full(401, float(options["mean_phi"]))
    # Plot first, then the report: if either cannot be written, neither is left behind.
    figure = plot_fit(
        result.data,
        model,
        f"{args.profile.name}: {spec.name} fitted",
        coordinate,
        subtitle=fit_subtitle(result),
        dimension=profile_dimension(args.profile),
    )
    save_figure(figure, plot, "--plot")
    try:
        write_json(report, args.output)
    except BaseException:
        plot.unlink(missing_ok=True)
        raise
    print(result.report())
    print(f"wrote {args.output} and {plot}")
