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
