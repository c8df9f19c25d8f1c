"""Homogeneous simple shear at controlled pressure: the calibration of the closure.

The particles of the plane-shear runs (spheres of 0.9, 1.0, 1.1 ``d_p``, the same contact
law and stiffness) are sheared without walls, in a triclinic periodic cell deformed at a
constant shear rate (Lees-Edwards conditions: LAMMPS ``fix deform/pressure`` with ``xy
erate`` and ``remap v``), while the cell height ``L_y`` is adjusted to hold the normal
stress ``P_yy`` at its target (``y pressure``, a proportional controller).  Pressure and
shear rate fixed set the inertia number ``I = gdot d_p sqrt(rho_p / P_yy)``.  Each case
(one pressure, one inertia number) is sheared in segments of one strain unit (a restart
file after each, resumable) until the volume fraction and the stress ratio are steady
over ``strain_average`` strain units; then ``phi``, ``mu = tau / P_yy``, the mean pressure
and the coordination number are averaged, with block standard errors.

Units as in :mod:`dilatancy.dem.config`: ``d_p``, ``rho_p = 1``, stresses in the unit of
``working_pressure`` (the contact stiffness gives ``overlap`` at the working pressure, as
in the plane-shear run the calibration is meant for).  The cases of one pressure are run
from the highest inertia number down, each starting from the last state of the one
before (a shorter transient); the first from an isotropic compression to the pressure.

Why ``P_yy`` and not the mean pressure: in simple shear the model's stress (2.9a) is
``-p I`` plus a pure shear, so ``sigma_yy = -p``; the walls of a plane-shear run measure
``sigma_yy``.  The DEM has small normal-stress differences: both pressures are reported.

Modules: ``config`` (:class:`DemCalibration`, its help texts and presets, packing seeds
and case names), ``deck`` (the LAMMPS data file and decks), ``reading`` (a case's raw
files, steady detection, :class:`CaseResult`), ``runner`` (:func:`run_calibration`: run
and resume, the manifest) and ``pooling`` (pooled errors, the closure fit and its report,
:func:`write_calibration`, :func:`pool_calibrations`).  The modules import each other,
never this package.
"""

# The names of ``__all__`` are the package's interface; the others (``X as X``) stay
# importable from here, as they were when the calibration was one module.
from dilatancy.dem.calibration.config import CALIBRATION_HELP as CALIBRATION_HELP
from dilatancy.dem.calibration.config import CALIBRATION_PRESETS, DemCalibration, calibration_preset
from dilatancy.dem.calibration.config import PACKING_SEED_STRIDE as PACKING_SEED_STRIDE
from dilatancy.dem.calibration.config import case_name as case_name
from dilatancy.dem.calibration.config import packing_seed as packing_seed
from dilatancy.dem.calibration.deck import LOOSE_SPACING as LOOSE_SPACING
from dilatancy.dem.calibration.deck import PROFILE_BINS as PROFILE_BINS
from dilatancy.dem.calibration.deck import initial_configuration as initial_configuration
from dilatancy.dem.calibration.deck import particle_volume as particle_volume
from dilatancy.dem.calibration.deck import preparation_deck as preparation_deck
from dilatancy.dem.calibration.deck import segment_deck as segment_deck
from dilatancy.dem.calibration.pooling import CASE_COLUMNS as CASE_COLUMNS
from dilatancy.dem.calibration.pooling import CLOSURE_PREFERENCE as CLOSURE_PREFERENCE
from dilatancy.dem.calibration.pooling import DRIFT_LIMIT as DRIFT_LIMIT
from dilatancy.dem.calibration.pooling import INTEGER_COLUMNS as INTEGER_COLUMNS
from dilatancy.dem.calibration.pooling import POOLED_INPUTS as POOLED_INPUTS
from dilatancy.dem.calibration.pooling import (
    fit_and_write_closure,
    pool_calibrations,
    write_calibration,
)
from dilatancy.dem.calibration.pooling import pooled_errors as pooled_errors
from dilatancy.dem.calibration.pooling import read_calibration_record as read_calibration_record
from dilatancy.dem.calibration.reading import Array as Array
from dilatancy.dem.calibration.reading import CaseResult, collect_case
from dilatancy.dem.calibration.reading import load_calibration as load_calibration
from dilatancy.dem.calibration.reading import read_case as read_case
from dilatancy.dem.calibration.runner import THERMO_LINE as THERMO_LINE
from dilatancy.dem.calibration.runner import Progress as Progress
from dilatancy.dem.calibration.runner import run_calibration

__all__ = [
    "CALIBRATION_PRESETS",
    "CaseResult",
    "DemCalibration",
    "calibration_preset",
    "collect_case",
    "fit_and_write_closure",
    "pool_calibrations",
    "run_calibration",
    "write_calibration",
]
