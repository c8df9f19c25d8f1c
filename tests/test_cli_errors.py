"""Every user mistake is one line: each subcommand on a table of bad inputs, and random
options and files thrown at the command line (hypothesis).

Each case asserts: a non-zero exit status, exactly one line on stderr starting
``dilatancy: error:`` (with the expected reason), no traceback, and no file left behind.
"""

import os
import warnings
from pathlib import Path

import pytest
from conftest import interruptible
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dilatancy.cli import main

CASE = ["--gap", "40", "--slip", "1.65", "--friction-ratio", "0.33", "--wall-phi", "0.56"]
CASE += ["--mean-phi", "0.585"]
FIT = ["fit", "good.csv", "--gap", "40", "--mean-phi", "0.585", "--wall-phi", "0.56"]
FIT += ["--free", "slip"]

GOOD_PROFILE = "y,u,phi\n" + "".join(f"{y},{1 - y / 40:.6f},0.585\n" for y in range(1, 40, 2))

FILES = {
    "good.csv": GOOD_PROFILE,
    "empty.csv": "",
    "header.csv": "y,u\n",
    "spaced.csv": "y, u\n1, 0.9\n3, 0.8\n5, 0.7\n",
    "outside.csv": "y,u\n-1,0.9\n3,0.8\n50,0.1\n",
    "zero_err.csv": "y,u,u_err\n1,0.9,0.0\n3,0.8,0.01\n5,0.7,0.01\n",
    "ragged.csv": "y,u\n1,0.9\n3\n",
    "words.csv": "y,u\n1,abc\n3,0.8\n",
    "underscore.toml": "friction_ratio = 0.33\ngap = 40\nslip = 1.65\nwall_phi = 0.56\n",
    "bad_key.toml": "frictionratio = 0.33\n",
    "bad.toml": "gap = [\n",
}

BAD = [
    # 1. outputs that cannot be written
    (["plane-shear", *CASE, "--output", "/proc/x.csv"], "/proc/x.csv"),
    (["plane-shear", *CASE, "--output", "."], "is a directory"),
    (["sweep", *CASE, "--slip", "1:2:3", "--output", "/proc/s.nc"], "/proc/s.nc"),
    (["figures", "--output", "/proc/figs"], "/proc/figs"),
    (["figures", "--output", "good.csv"], "is a file, not a directory"),
    (["dem", "plane-shear", "--preset", "smoke", "--output", "/proc/x"], "/proc/x"),
    (["dem", "calibrate", "--preset", "smoke", "--output", "/proc/x"], "/proc/x"),
    # 2. partial outputs: the plot fails, so the report must not be left behind
    ([*FIT, "--output", "fit.json", "--plot", "/proc/x.png"], "/proc/x.png"),
    # 3. formats chosen silently
    (["plane-shear", *CASE, "--output", "out.xlsx"], "unknown format '.xlsx'"),
    (["sweep", *CASE, "--slip", "1:2:3", "--output", "s.txt"], "unknown format '.txt'"),
    ([*FIT, "--output", "fit.json", "--plot", "fit.xyz"], "unknown format '.xyz'"),
    ([*FIT, "--output", "fit.txt"], "unknown format '.txt'"),
    # 4. input files
    ([*FIT[:1], "empty.csv", *FIT[2:], "--output", "f.json"], "is empty"),
    ([*FIT[:1], "header.csv", *FIT[2:], "--output", "f.json"], "no data rows"),
    ([*FIT[:1], "outside.csv", *FIT[2:], "--output", "f.json"], "must lie in [0, 40]"),
    ([*FIT[:1], "zero_err.csv", *FIT[2:], "--output", "f.json"], "'u_err' must be > 0"),
    ([*FIT[:1], "ragged.csv", *FIT[2:], "--output", "f.json"], "line 3 has 1 values"),
    ([*FIT[:1], "words.csv", *FIT[2:], "--output", "f.json"], "line 2 is not numeric"),
    ([*FIT[:1], "missing.csv", *FIT[2:], "--output", "f.json"], "No such file"),
    ([*FIT[:1], ".", *FIT[2:], "--output", "f.json"], "Is a directory"),
    ([*FIT, "--bin-width", "50", "--output", "f.json"], "--bin-width must be in (0, 40]"),
    # 5. case files and names
    (["plane-shear", "--case", "bad_key.toml", "--output", "x.csv"], "unknown option"),
    (["plane-shear", "--case", "bad.toml", "--output", "x.csv"], "not valid TOML"),
    ([*FIT, "--free", "slip,frictionratio", "--output", "f.json"], "cannot fit"),
    ([*FIT, "--free", "slip,slip", "--output", "f.json"], "--free names 'slip' twice"),
    (
        ["dem", "plane-shear", "--preset", "smoke", "--wall-diameter", "0.7", "--output", "d"],
        "--wall-diameter must be 1.0 or 0.5",
    ),
    # 7. resources
    (["plane-shear", *CASE, "--points", "10000000", "--output", "x.csv"], "[2, 100000]"),
    (["sweep", *CASE, "--slip", "1:2:10000000", "--output", "s.nc"], "above the 1000000"),
    (
        ["sweep", *CASE, "--slip", "1:2:2000", "--ell", "5:10:1000", "--output", "s.nc"],
        "a sweep of 2000000 cases",
    ),
    # 8. every swept value is checked before the sweep, lists as well as ranges
    (
        ["sweep", *CASE, "--friction-ratio", "0.33,1.5", "--output", "s.csv"],
        "--friction-ratio must be in (0, 1]",
    ),
    (["sweep", *CASE, "--slip", "1,nan", "--output", "s.csv"], "--slip must be a finite"),
    (
        [
            *["sweep", *CASE[:2], *CASE[4:8], "--gravity", "--normal-stress", "23"],
            *["--slip", "1", "--gap", "40,30", "--base-at", "35", "--output", "s.csv"],
        ],
        "--base-at must be in (0, 30]",
    ),
    # 9. solver messages that name the inputs
    (
        ["plane-shear", *CASE[2:-2], "--mean-phi", "0.62", "--gap", "1.5", "--output", "x.csv"],
        "no volume-fraction profile found for gap=1.5, ell=10",
    ),
    # 10. overflow: a closure scale beyond floating point is an error, not warnings
    (
        ["plane-shear", *CASE, "--alpha", "1e300", "--output", "x.csv"],
        "non-finite entries (the equations overflow",
    ),
    # 11. DEM inputs refused before any run
    (
        ["dem", "plane-shear", "--preset", "smoke", "--seed", "-3", "--output", "d"],
        "--seed must be an integer >= 0",
    ),
    (
        ["dem", "plane-shear", "--preset", "smoke", "--strain-steady", "nan", "--output", "d"],
        "--strain-steady must be a finite number >= 0",
    ),
    (
        ["dem", "plane-shear", "--preset", "smoke", "--inertia-number", "5", "--output", "d"],
        "--inertia-number must be in (0, 0.5)",
    ),
    (
        ["dem", "calibrate", "--preset", "smoke", "--strain-steady", "inf", "--output", "d"],
        "--strain-steady must be a finite number >= 0",
    ),
    (
        [
            *["dem", "plane-shear", "--preset", "smoke"],
            *["--gravity", "--stress-controlled", "--output", "d"],
        ],
        "--stress-controlled applies without gravity",
    ),
    (
        ["dem", "plane-shear", "--preset", "smoke", "--normal-stress", "5", "--output", "d"],
        "--normal-stress applies only with --gravity or --stress-controlled",
    ),
    (
        ["dem", "plane-shear", "--preset", "smoke", "--export", "e", "--output", "d"],
        "without --output, --resume",
    ),
    # 12. options
    (
        ["start-up", *CASE[:8], "--strain", "1", "--initial-phi", "abc", "--output", "x.nc"],
        "--initial-phi must be a number (uniform phi), FILE.csv with columns y,phi, or",
    ),
    (["plane-shear", *CASE], "--output"),
    (["plane-shear", "--gap", "40", "--output", "x.csv"], "missing required option --slip"),
    (["dem", "calibrate", "--preset", "smoke", "--np", "0", "--output", "c"], "--np must be"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _tree(directory):
    return sorted(
        os.path.relpath(os.path.join(root, name), directory)
        for root, dirs, files in os.walk(directory)
        for name in files + dirs
    )


def _one_line_error(capsys, args, code):
    err = capsys.readouterr().err
    assert code != 0, args
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("dilatancy: error: "), (args, err)
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(("args", "reason"), BAD, ids=[" ".join(a)[:60] for a, _ in BAD])
def test_bad_input_is_one_line_and_writes_nothing(workdir, capsys, args, reason):
    before = _tree(workdir)
    code = main(args)
    line = _one_line_error(capsys, args, code)
    assert reason in line, line
    assert _tree(workdir) == before


NAMED = [
    # (arguments, exit status, what the one line must say)
    (["dem"], 2, "required: {plane-shear,annular-shear,calibrate,fit-closure,collect}"),
    ([], 2, "required: {plane-shear,annular-shear,"),
    (["plane-shear", "--slip", "1", "--friction-ratio", "0.5", "--mean-phi", "0.585",
      "--wall-phi", "0.56", "--output", "x.csv"], 2, "missing required option --gap"),
    (["sweep", "--gap", "40", "--slip", "0.5:2:0", "--friction-ratio", "0.5", "--output",
      "s.csv"], 1, "--slip: the count of start:stop:count must be >= 1, got '0'"),
    (["dem", "plane-shear", "--preset", "smoke", "--gap", "0.5", "--output", "d"], 1,
     "--bin-width must be at most half the gap (0.25 d_p), got 2.0"),
    (["figures", "--figure2-wall-phi", "0.7", "--output", "f"], 1,
     "--figure2-wall-phi must be in (0.5, 0.63)"),
    (["plane-shear", *CASE[2:], "--gap", "1e-3", "--output", "x.csv"], 1,
     "--gap must be >= 1 (W in d_p: at least one particle across), got 0.001"),
    (["fit", "good.csv", "--gap", "23", "--gravity", "--normal-stress", "23", "--wall-phi",
      "0.58", "--free", "mean-phi,slip", "--output", "f.json"], 1,
     "--free 'mean_phi' applies only without gravity"),  # not "give a starting value"
    (["plane-shear", *CASE[2:], "--gap", "100000", "--output", "x.csv"], 1,
     "a gap above 1000 ell: wall layers"),  # why a residual of 1e-15 did not converge
    (["plane-shear", "--output", "x.csv", "--gap", "40", "--sli", "1"], 2,
     "unrecognized arguments: --sli 1"),  # no prefix matching: --sli is not --slip
]  # fmt: skip


@pytest.mark.parametrize(
    ("args", "code", "reason"), NAMED, ids=[" ".join(a)[:50] for a, _, _ in NAMED]
)
def test_messages_name_the_option_its_value_and_the_exit_status_says_whose_fault(
    workdir, capsys, args, code, reason
):
    """Usage errors (a missing option, an unknown one, no subcommand) exit 2, failures of
    valid work 1; each line names the option as typed and, where a range is violated,
    the range and the value."""
    status = main(args)
    line = _one_line_error(capsys, args, status)
    assert status == code, (args, status, line)
    assert reason in line, line
    assert "_" not in line.split(":")[2].split()[0]  # the option, never its Python name


def test_a_layer_narrower_than_ell_is_solved_with_a_one_line_warning(workdir, capsys):
    args = ["plane-shear", "--gap", "5", "--slip", "1", "--friction-ratio", "0.5"]
    args += ["--wall-phi", "0.56", "--mean-phi", "0.585", "--output", "narrow.csv"]
    assert main(args) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "dilatancy: warning: ell = 10 exceeds the width 5 of the layer: the model assumes "
        "ell well below the flow's size"
    ]
    assert (workdir / "narrow.csv").exists()


@pytest.mark.parametrize(
    ("args", "blocked"),
    [
        (["figures", "--output", "out"], "figure3.png"),
        (["compare", "good.csv", "--gap", "40", "--models", "constant-phi", "--output", "out"],
         "comparison.png"),
    ],
)  # fmt: skip
def test_a_command_writing_several_files_checks_them_all_before_the_first(
    workdir, capsys, args, blocked
):
    """A directory in the way of the last file refuses the command before any work, so
    no partial set (figure2.png and CSVs without figure3.png) is left behind."""
    (workdir / "out" / blocked).mkdir(parents=True)
    before = _tree(workdir)
    line = _one_line_error(capsys, args, main(args))
    assert f"{blocked} is a directory, not a file" in line
    assert _tree(workdir) == before


def test_the_api_names_its_own_argument():
    """A Python call's error names the Python argument, not the command line's option."""
    from dilatancy import ParameterError, PlaneShear, solve_plane_shear

    case = PlaneShear(gap=40, slip=1, friction_ratio=0.5, wall_phi=0.56, mean_phi=0.585)
    solution = solve_plane_shear(case)
    with pytest.raises(ParameterError, match=r"^path x.txt: unknown format"):
        solution.write("x.txt")
    # Sizes are bounded in the library as on the command line (no 8 GB dataset).
    with pytest.raises(ParameterError, match=r"points must be an integer in \[2, 100000\]"):
        solution.to_dataset(points=10**9)


def test_overflow_is_one_line_without_numpy_warnings(workdir, capsys):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code = main(["plane-shear", *CASE, "--alpha", "1e300", "--output", "x.csv"])
    _one_line_error(capsys, ["--alpha 1e300"], code)
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)]


def test_underscore_spellings_are_accepted(workdir, capsys):
    """Case files and --free accept the Python spelling (friction_ratio) as well."""
    assert (
        main(
            ["plane-shear", "--case", "underscore.toml", "--mean-phi", "0.585", "--output", "a.csv"]
        )
        == 0
    )
    assert main(["plane-shear", *CASE, "--output", "b.csv"]) == 0
    assert (workdir / "a.csv").read_bytes() == (workdir / "b.csv").read_bytes()
    assert main([*FIT, "--free", "slip,friction_ratio", "--output", "f.json"]) == 0
    # Suffixes in any case: OUT.NC is NetCDF (HDF5 signature), not CSV.
    assert main(["plane-shear", *CASE, "--output", "OUT.NC"]) == 0
    assert (workdir / "OUT.NC").read_bytes()[1:4] == b"HDF"


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith("dilatancy ")


def test_every_option_has_help():
    """Every option of every subcommand says what it is (argparse's own -h aside)."""
    import argparse

    from dilatancy.cli import build_parser

    def parsers(parser):
        yield parser
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    yield from parsers(sub)

    missing = [
        f"{parser.prog} {action.option_strings or action.dest}"
        for parser in parsers(build_parser())
        for action in parser._actions
        if not isinstance(action, (argparse._HelpAction, argparse._SubParsersAction))
        and not action.help
    ]
    assert missing == []


OPTION_NAMES = [
    "--gap",
    "--ell",
    "--slip",
    "--friction-ratio",
    "--wall-phi",
    "--base-phi",
    "--mean-phi",
    "--mid-velocity",
    "--normal-stress",
    "--base-at",
    "--phi-min",
    "--phi-max",
    "--alpha",
    "--points",
]
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.text(alphabet="0123456789.-+eEinfa,:x ", max_size=8),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    options=st.lists(st.tuples(st.sampled_from(OPTION_NAMES), VALUES), max_size=5),
    flags=st.lists(st.sampled_from(["--gravity", "--constant-phi"]), max_size=2, unique=True),
    command=st.sampled_from(["plane-shear", "sweep", "vertical-chute"]),
)
def test_random_options_never_give_a_traceback(workdir, capsys, options, flags, command):
    """Random values for random options (and the required ones): either a result or one
    error line, never a traceback."""
    args = [command, *CASE]
    for name, value in options:
        args += [name, value] if not value.startswith("-") else [f"{name}={value}"]
    args += [*flags, "--output", "out.csv"]
    (workdir / "out.csv").unlink(missing_ok=True)
    code = main(args)
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert code in (0, 1, 2)
    lines = captured.err.splitlines()
    if code != 0:
        assert len(lines) == 1 and lines[0].startswith("dilatancy: error: "), captured.err
        assert not (workdir / "out.csv").exists()  # nothing written by a failed command
    else:
        assert all(line.startswith("dilatancy: warning: ") for line in lines), captured.err
        assert (workdir / "out.csv").exists()


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    text=st.one_of(
        st.text(alphabet="yuphi_er,.0123456789-\n e", max_size=80),
        st.lists(st.tuples(st.floats(-5, 45), st.floats(-2, 2)), min_size=0, max_size=6).map(
            lambda rows: "y,u\n" + "".join(f"{a!r},{b!r}\n" for a, b in rows)
        ),
    ),
    toml=st.text(alphabet='gapslip=_-"[] 0123456789.\n', max_size=40),
)
def test_random_files_never_give_a_traceback(workdir, capsys, text, toml):
    (workdir / "random.csv").write_text(text)
    (workdir / "random.toml").write_text(toml)
    for args in (
        [
            "fit",
            "random.csv",
            "--gap",
            "40",
            "--mean-phi",
            "0.585",
            "--wall-phi",
            "0.56",
            "--free",
            "slip",
            "--output",
            "r.json",
        ],
        ["plane-shear", "--case", "random.toml", "--output", "r.csv"],
        ["dem", "collect", "run", "--output", "collected"],
    ):
        run = workdir / "run"  # a run directory whose config.json is the random text
        run.mkdir(exist_ok=True)
        (run / "config.json").write_text(text)
        code = main(args)
        captured = capsys.readouterr()
        assert "Traceback" not in captured.err
        assert code in (0, 1, 2)
        if code != 0:
            lines = captured.err.splitlines()
            assert len(lines) == 1 and lines[0].startswith("dilatancy: error: "), captured.err


def test_interrupted_sweep_stops_its_workers_and_writes_nothing(tmp_path):
    """SIGINT (Ctrl-C) and SIGTERM during a sweep of 2e5 cases on two workers: exit 130 /
    143 within 3 s, one error line after the progress, no worker left, no file."""
    import signal
    import subprocess
    import sys
    import time

    for sig, status in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        out = tmp_path / "big.nc"
        args = ["sweep", *CASE[:8], "--mean-phi", "0.585", "--slip", "0.5:2:1000"]
        args += ["--friction-ratio", "0.1:0.9:200", "--workers", "2", "--output", str(out)]
        proc = subprocess.Popen(
            [sys.executable, "-m", "dilatancy.cli", *args],
            stderr=subprocess.PIPE,
            text=True,
            preexec_fn=interruptible,
        )
        deadline = time.time() + 30
        children: list[str] = []
        while time.time() < deadline and len(children) < 2:
            time.sleep(0.2)
            children = subprocess.run(
                ["pgrep", "-P", str(proc.pid)], capture_output=True, text=True
            ).stdout.split()
        time.sleep(1.0)
        proc.send_signal(sig)
        started = time.time()
        _, err = proc.communicate(timeout=30)
        assert time.time() - started < 3  # 2e5 cases: ended, workers and all, within 3 s
        assert proc.returncode in (status, -sig)  # SIGTERM: 128 + 15 through SystemExit
        if sig == signal.SIGINT:
            assert err.splitlines()[-1] == "dilatancy: error: interrupted"
        assert "Traceback" not in err
        time.sleep(0.5)
        assert [c for c in children if os.path.exists(f"/proc/{c}")] == []
        assert not out.exists()


@pytest.mark.parametrize("delay", [0.15, 0.3, 0.8])
def test_ctrl_c_while_a_command_starts_is_exit_130_without_a_traceback(tmp_path, delay):
    """SIGINT at any moment of a command's start (its modules, numpy, matplotlib being
    imported; or the work begun): exit status 130 and one line, never a traceback.  (The
    interpreter's own start, the first ~0.05 s, is before any Python code can listen.)"""
    import signal
    import subprocess
    import sys
    import time

    script = Path(sys.executable).parent / "dilatancy"
    proc = subprocess.Popen(
        [str(script), "figures", "--output", str(tmp_path / "figures")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=interruptible,
    )
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    if proc.returncode == 0:  # finished before the signal came: nothing to check
        return
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "dilatancy: error: interrupted"


def test_ctrl_c_inside_an_extension_module_import_is_an_interrupt(monkeypatch, capsys):
    """numpy turns a SIGINT during its initialisation into ``ImportError("initialization
    failed")`` raised from the KeyboardInterrupt (seen on a loaded machine): exit 130
    and one line, as any interrupt; another ImportError is not an interrupt."""
    from dilatancy.cli import program

    def interrupted_import(name):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(program, "import_module", interrupted_import)
    assert program.main(["figures", "--output", "out"]) == 130
    assert capsys.readouterr().err == "dilatancy: error: interrupted\n"

    def missing(name):
        raise ImportError("no module named x")

    monkeypatch.setattr(program, "import_module", missing)
    with pytest.raises(ImportError, match="no module named x"):
        program.main(["figures", "--output", "out"])


def test_the_python_api_validates_its_domain():
    from dilatancy import ParameterError, PlaneShear, solve_plane_shear

    case = PlaneShear(gap=40, slip=1.65, friction_ratio=0.33, wall_phi=0.56, mean_phi=0.585)
    for tol in (0, -1e-8, float("nan"), 1.0):
        with pytest.raises(ParameterError, match="tol must be in"):
            solve_plane_shear(case, tol=tol)
    solution = solve_plane_shear(case)
    for method in (solution.velocity, solution.shear, solution.velocity_third_derivative):
        for y in (100.0, -1.0, float("nan")):
            with pytest.raises(ParameterError, match=r"y must be finite and in \[0, 40\]"):
                method([y])
    with pytest.raises(ParameterError, match="y must be finite"):
        solution.fields([float("nan")])


@pytest.mark.parametrize(
    ("library", "command_line"),
    [
        ("mean_phi must be in (0.5, 0.63)", "--mean-phi must be in (0.5, 0.63)"),
        ("gap must be > 0 (in d_p), got -1", "--gap must be > 0 (in d_p), got -1"),
        ("closure and `alpha` exclude each other", "--closure and --alpha exclude each other"),
        ("the gap is wider than `ell` times 1000", "the gap is wider than --ell times 1000"),
        ("free 'friction_ratio': give base_phi", "--free 'friction_ratio': give --base-phi"),
        ("`model` ngf predicts a uniform phi", "--model ngf predicts a uniform phi"),
        ("NGF's `amplitude` of xi", "NGF's --cooperativity of xi"),
        ("slip and friction (3.2) at both walls", "--slip and friction (3.2) at both walls"),
        ("the slip at the wall, `unknown`", "the slip at the wall, unknown"),
    ],
)
def test_the_command_line_renames_exactly_the_parameters_a_message_names(library, command_line):
    """A compound name anywhere, a one-word name in backquotes or first: the option; a
    quoted value, prose and unknown names stay (errors.py states the convention)."""
    from dilatancy.cli.messages import cli_message

    assert cli_message(library) == command_line
