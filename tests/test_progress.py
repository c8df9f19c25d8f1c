"""Progress lines: rewritten in place on a terminal, whole lines in a log."""

import io

from dilatancy.dem.pipeline import DemProgress
from dilatancy.progress import ProgressBar
from dilatancy.sweep import SweepProgress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_log_gets_one_whole_line_per_tenth():
    log = io.StringIO()
    bar = ProgressBar("job", log)
    for k in range(101):
        bar.update(k / 100, f"{k}/100")
    bar.finish()
    lines = log.getvalue().split("\n")
    assert "\r" not in log.getvalue()
    assert lines[-1] == ""  # every line ended
    assert [line.split("] ")[1] for line in lines[:-1]] == [f"{k}/100" for k in range(0, 101, 10)]
    assert lines[-2] == f"job [{'#' * 30}] 100/100"


def test_a_log_gets_the_last_state_of_a_run_that_ends_early():
    log = io.StringIO()
    bar = ProgressBar("job", log)
    for k in range(56):
        bar.update(k / 100, f"{k}/100")
    bar.finish()
    bar.finish()
    lines = log.getvalue().splitlines()
    assert [line.split("] ")[1] for line in lines] == [
        *(f"{k}/100" for k in range(0, 51, 10)),
        "55/100",
    ]


def test_a_terminal_line_is_rewritten_and_ended_once():
    screen = Terminal()
    bar = ProgressBar("job", screen)
    bar.update(0.5, "half")
    bar.update(0.5, "half")  # nothing new: nothing written
    bar.update(0.51, "just over half")  # the same bar within REFRESH: not rewritten
    bar.update(1.0, "done")  # the end closes the line
    bar.update(1.0, "done")
    bar.finish()  # already closed
    assert screen.getvalue() == (f"\rjob [{'#' * 15}{'.' * 15}] half\rjob [{'#' * 30}] done\n")


def test_interrupted_terminal_line_is_ended_by_finish():
    screen = Terminal()
    bar = SweepProgress(screen)
    bar(1, 4, 2.0)
    assert not screen.getvalue().endswith("\n")
    bar.finish()
    assert screen.getvalue().endswith("1/4 cases, ETA   6.0 s\n")


def test_dem_progress_reports_strain_and_eta_in_a_log():
    log = io.StringIO()
    bar = DemProgress(log)
    bar(0.0, 8.0, 0.0)
    assert log.getvalue().startswith("DEM [") and "strain   0.00/8.00" in log.getvalue()
    assert log.getvalue().endswith("min\n")


def test_dem_progress_without_a_rate_shows_no_estimate():
    """A resumed run has no rate until its first new segment (a sweep none before its
    first case): no ETA, not 'nan'."""
    log = io.StringIO()
    bar = DemProgress(log)
    bar(1.0, 13.0, 1.0)
    bar.finish()
    assert "ETA     -- min" in log.getvalue() and "nan" not in log.getvalue()
    log = io.StringIO()
    sweep = SweepProgress(log)
    sweep(0, 4, 0.0)
    sweep.finish()
    assert "0/4 cases, ETA    -- s" in log.getvalue() and "nan" not in log.getvalue()
