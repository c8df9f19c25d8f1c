"""Shared fixtures."""

import pytest

from dilatancy import solve_plane_shear
from dilatancy.presets import figure2_cases, figure3_cases


@pytest.fixture(scope="session")
def figure2():
    """Solutions of every figure-2 case, keyed like :func:`figure2_cases`."""
    return {k: solve_plane_shear(c) for k, c in figure2_cases().items()}


@pytest.fixture(scope="session")
def figure3():
    """Solutions of every figure-3 case."""
    return {k: solve_plane_shear(c) for k, c in figure3_cases().items()}


def interruptible():
    """``preexec_fn`` of a subprocess a test sends SIGINT to: its default handling back.

    A shell running the suite in the background (``make test &``) starts it with SIGINT
    ignored, which the child would inherit (Python then installs no KeyboardInterrupt
    handler, and Ctrl-C would do nothing, as the shell intends for background jobs).
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slow`` run only when ``-m`` names them (``pytest -m slow``), as the
    marker's declaration in pyproject.toml says."""
    if "slow" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="slow: run with -m slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
