"""Walton (1993), section 3, as a sweep: ``chuteflow reproduce walton1993 [--quick]``.

O. R. Walton, *Numerical simulation of inclined chute flows of monodisperse, inelastic, frictional
spheres*, Mech. Mater. 16 (1993) 239-247.  The study (:func:`study_spec`):

- the depth series N/d^2 = 1.24, 2.5, 5, 10, 20, 40 at e = 0.85, mu = 0.4 (spheres and plane), 17 deg
  (Fig. 1.1-1.6 and Fig. 2);
- Fig. 2's variations of e (0.75, 0.85, 0.95) and mu (0.4, 0.5);
- the regime cases: mu < tan(theta), 0.5 spheres per d^2, 1-2 per d^2, mu > 2 tan(theta), a range of angles
  at mu = 0.4;
- the stiffness cases: K1 x 1, x 10, x 100 at a deep (20) and a shallow (2.5) depth.

Every claim of section 3 (:data:`CLAIMS`) is evaluated by code from the measured outputs (the summaries
and the time-averaged profiles, :func:`profile_metrics`), and ``report.md`` / ``report.html`` give each
claim, the measured outcome and whether it holds, with the figures.  ``--quick`` (:data:`QUICK`) is a
reduced study: a 5 d x 5 d cell, depths up to 10, fewer variations, K1 x 100 only at the shallow depth,
shorter runs and dt = t_c/25; it finishes in 5-10 minutes on 2 cores.

Modules: :mod:`.study` (settings and cases), :mod:`.profiles` (profile measures), :mod:`.table` (the study
table, one row per run), :mod:`.realisations` (one row per case: the mean over its seeds), :mod:`.claims`
(section 3 as code), :mod:`.deep` (the deep beds run long, as cases of the study), :mod:`.figures`,
:mod:`.report` (report and ``reproduce``).
"""

from __future__ import annotations

from ..common import estimate
from ..evidence import FAILS, HOLDS, INCONCLUSIVE, UNTESTED
from .claims import (
    CLAIMS,
    DEPENDS,
    OPEN,
    Claim,
    Outcome,
    c_angle_range,
    c_deep_plug,
    c_deepest_density,
    c_depth_speed,
    c_elastic_shear,
    c_elastic_slower,
    c_energy_split,
    c_high_friction,
    c_intermediate_density,
    c_low_friction,
    c_one_two,
    c_overlap_deep,
    c_overlap_shallow,
    c_shallow_density,
    c_shallow_monotonic,
    c_shear_thinner,
    c_slowest_shear_throughout,
    c_sparse,
    c_stiff_deep_shear,
    c_stiff_deep_slower,
    c_stiff_shallow,
    evaluate_by_state,
    evaluate_claims,
    spearman,
    threshold_range,
)
from .deep import STATES, deep_sweep, export, merge, window_profiles
from .deep import verdict as deep_verdict
from .figures import (
    figures,
    plot_shear_layer,
    plot_stiffness,
)
from .profiles import (
    density_decreasing,
    density_interior_maximum,
    density_margins,
    density_shape,
    flow_top,
    plug_at,
    profile_metrics,
    slabs,
)
from .realisations import CASE_KEYS, by_case
from .report import (
    CASE_HEADER,
    CLAIM_HEADER,
    case_rows,
    claims_rows,
    report,
    reproduce,
    write_report,
)
from .study import (
    FULL,
    PAPER,
    QUICK,
    SPEED_MODEL,
    START_MARGIN,
    TAN17,
    Settings,
    start_velocity,
    study_case,
    study_spec,
)
from .table import (
    BLOCK_NUMBERS,
    BLOCK_PROPERTIES,
    COLUMNS,
    block_measures,
    study_table,
)

__all__ = [
    "CASE_KEYS",
    "by_case",
    "CLAIMS",
    "DEPENDS",
    "STATES",
    "deep_sweep",
    "deep_verdict",
    "evaluate_by_state",
    "export",
    "merge",
    "window_profiles",
    "BLOCK_NUMBERS",
    "BLOCK_PROPERTIES",
    "CASE_HEADER",
    "CLAIM_HEADER",
    "COLUMNS",
    "Claim",
    "FAILS",
    "FULL",
    "HOLDS",
    "INCONCLUSIVE",
    "OPEN",
    "Outcome",
    "PAPER",
    "QUICK",
    "SPEED_MODEL",
    "START_MARGIN",
    "Settings",
    "TAN17",
    "UNTESTED",
    "block_measures",
    "c_angle_range",
    "c_deep_plug",
    "c_deepest_density",
    "c_depth_speed",
    "c_elastic_shear",
    "c_elastic_slower",
    "c_energy_split",
    "c_high_friction",
    "c_intermediate_density",
    "c_low_friction",
    "c_one_two",
    "c_overlap_deep",
    "c_overlap_shallow",
    "c_shallow_density",
    "c_shallow_monotonic",
    "c_shear_thinner",
    "c_slowest_shear_throughout",
    "c_sparse",
    "c_stiff_deep_shear",
    "c_stiff_deep_slower",
    "c_stiff_shallow",
    "case_rows",
    "claims_rows",
    "estimate",
    "evaluate_claims",
    "threshold_range",
    "figures",
    "density_decreasing",
    "density_interior_maximum",
    "density_margins",
    "density_shape",
    "flow_top",
    "plot_shear_layer",
    "plot_stiffness",
    "plug_at",
    "profile_metrics",
    "report",
    "reproduce",
    "slabs",
    "spearman",
    "start_velocity",
    "study_case",
    "study_spec",
    "study_table",
    "write_report",
]
