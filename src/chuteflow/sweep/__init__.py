"""Parameter sweeps (``chuteflow sweep``): many cases of one base config, run on dask.distributed.

A sweep file (TOML)::

    name = "depth-series"                 # optional; default: the file's stem
    seeds = [0, 1, 2]                     # optional replicas: each case once per init.seed
    base = "base.toml"                    # a run config file (relative to this file), or inline tables:
    # [base]
    # particles = { per_area = 5.0 }
    # run = { duration = 2.0 }

    [grid]                                # the product of every combination
    "particles.per_area" = [1.24, 2.5, 5, 10]
    "contact.restitution" = [0.75, 0.85, 0.95]

    [[cases]]                             # a list of override sets (with a grid: each one x every grid point)
    label = "walton"                      # optional name shown in the tables
    "contact.friction" = 0.4

Keys are ``section.key`` of the run config (``chuteflow run --set``), quoted or as TOML dotted keys.

Each case runs in ``OUT/cases/<hash>/``, ``<hash>`` a short hash of its effective config (the whole
validated config, so equal configs are one case).  A case with a ``summary.json`` is finished and skipped,
one with a checkpoint but no summary is resumed; a sweep killed half-way and started again redoes nothing
that finished.  A case whose overrides are invalid, or whose run fails, gets ``error.txt`` (one line) and is
reported; the others go on.  Each case runs in its own Python process (``python -m chuteflow.sweep DIR``,
output in ``process.log``, where and how in ``run.json``) started by a Dask task, with ``NUMBA_NUM_THREADS`` set
so that workers x threads = cores (a small case, under 1,000 spheres per thread, gets fewer).

Results: ``sweep.csv`` and ``sweep.nc`` (every summary metric, each case's status and regime; over the swept
parameters as dimensions when they form a full product, else over a ``case`` dimension with the parameters
as coordinates) and figures in ``OUT/figures/``.

Modules: :mod:`.spec` (the sweep file and its cases), :mod:`.case` (one case in its own process),
:mod:`.run` (running on Dask), :mod:`.table` (gathering), :mod:`.figures`, :mod:`.names` (file names).
"""

from __future__ import annotations

from .case import (
    case_main,
    run_case_task,
    running_count,
    terminate_running,
    worker_facts,
)
from .figures import (
    REGIME_COLORS,
    STYLE,
    Profile,
    plot_depth_profiles,
    plot_regime_map,
    plot_velocity_vs_depth,
    read_profile,
    read_profile_blocks,
    save,
    write_figures,
)
from .names import (
    CASE,
    CHECKPOINT,
    ERROR,
    LOG,
    NOT_METRICS,
    RUN,
    SUMMARY,
    read_error,
)
from .run import (
    RATE_PER_CORE,
    available_cores,
    dask_client,
    estimate_seconds,
    measured_rate,
    prepare,
    run_sweep,
)
from .spec import (
    LATER_FIELDS,
    Case,
    SweepSpec,
    case_hash,
    flatten,
    make_case,
)
from .table import (
    SweepResult,
    case_row,
    gather,
    print_table,
    to_dataset,
)

__all__ = [
    "CASE",
    "CHECKPOINT",
    "Case",
    "ERROR",
    "LATER_FIELDS",
    "LOG",
    "NOT_METRICS",
    "Profile",
    "RATE_PER_CORE",
    "REGIME_COLORS",
    "RUN",
    "STYLE",
    "SUMMARY",
    "SweepResult",
    "SweepSpec",
    "available_cores",
    "case_hash",
    "case_main",
    "case_row",
    "dask_client",
    "estimate_seconds",
    "flatten",
    "gather",
    "make_case",
    "measured_rate",
    "plot_depth_profiles",
    "plot_regime_map",
    "plot_velocity_vs_depth",
    "prepare",
    "print_table",
    "read_error",
    "read_profile",
    "read_profile_blocks",
    "run_case_task",
    "run_sweep",
    "running_count",
    "save",
    "terminate_running",
    "to_dataset",
    "worker_facts",
    "write_figures",
]
