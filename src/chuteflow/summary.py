"""A run's summary (``summary.json``): the verdict with its evidence, the averages with their intervals, the
energy balance, the base traction, the timing; built from the runner's state at the end of a run.

The runner (:mod:`chuteflow.runner`) steps and observes; this module only reads what it gathered.
"""

from __future__ import annotations

import math
import platform
from pathlib import Path

import numba
import numpy as np

from . import __version__, sizes, tilt
from .jsonable import strict as strict_json
from .measure.averages import steady_averages
from .measure.timeseries import energy_residual
from .units import reduced_time


def provenance() -> dict:
    import subprocess

    try:
        here = Path(__file__).resolve().parent
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                                timeout=5).stdout.strip() or None
    except Exception:
        commit = None
    return {"chuteflow": __version__, "numba": numba.__version__, "numpy": np.__version__, "git_commit": commit,
            "threads": numba.get_num_threads(), "host": platform.node(), "python": platform.python_version()}


#: the averages whose 95 % intervals a summary keeps (``intervals``), and the averaging window's numbers it
#: keeps (``averaging``), of ``measure.averages.steady_averages``' result
INTERVALS = ("mean_velocity", "mass_flux", "flow_height", "max_overlap", "overlap_p99", "max_overlap_window",
             "normal_fraction", "tangential_fraction")
AVERAGING = ("t_start", "t_end", "samples", "blocks", "n_eff_velocity", "correlation_time", "correlation_from",
             "resolved", "widening")


def averaging_need(run, check: dict) -> float:
    """The averaging window a steady run needs (s): max(run.averaging, 2 run.averaging_samples tau_int),
    tau_int that of the slowest series of the steady test over the whole steady span (``check``)."""
    tau = check.get("slowest_correlation_time", math.nan)
    need = 2.0 * run.averaging_samples * tau if tau is not None and math.isfinite(tau) else 0.0
    return max(run.averaging, need)


def build(runner) -> dict:
    """The run's ``summary.json``: its verdict with the evidence, the averages over the averaging window with
    their 95 % intervals (each with the n_eff it rests on), the energy balance, the base traction check, the
    timing, and the reduced numbers; from the runner's state at the end of the run (``Runner.finish``)."""
    sim, st, cfg, p = runner.sim, runner.state, runner.sim.config, runner.sim.params
    ts = st.series
    t = ts.times
    data = ts.data
    declared = st.steady_from is not None
    check = runner._confirm() if declared else None
    # a steady verdict stands only if the test also passes over the whole steady span (a run cut by
    # run.duration before its averaging ended may not): else the run is undecided, without averages
    steady = bool(declared and check["verdict"])
    # averages over the averaging window, after the verdict (as the profiles); the steady test itself is
    # confirmed over the whole steady span [steady_from, end] (``check``), which also measures the
    # correlation time of the slowest series that the window's effective samples are counted in
    start = st.detected_at if declared else float(t[-1])
    tau = check.get("slowest_correlation_time") if declared else None
    avg = steady_averages(t, data, start, angle=cfg.chute.angle, gravity=cfg.chute.gravity,
                          correlation_time=tau)
    iv = avg["intervals"]
    # without a steady state the base traction is reported over the later half of the run (its mean
    # acceleration is then the evidence of an accelerating or arrested bed)
    late = avg if steady else steady_averages(t, data, 0.5 * float(t[-1]), angle=cfg.chute.angle,
                                              gravity=cfg.chute.gravity)
    # averages exist only over a steady window; otherwise NaN (instantaneous values are under "final")
    mean = {name: (iv[name]["mean"] if steady else math.nan) for name in
            ("mean_velocity", "mass_flux", "flow_height", "height_99", "kinetic_translational",
             "kinetic_rotational", "contacts_per_particle", "max_overlap")}
    final = {name: float(data[name][-1]) for name in
             ("mean_velocity", "mass_flux", "flow_height", "kinetic", "max_overlap", "contacts_per_particle")}
    sel = t >= start - 1e-12
    if not sel.any():
        sel = t >= t[-1]
    i0 = int(np.argmax(sel))
    dw = float(ts["gravity_work"][-1] - ts["gravity_work"][i0])
    dn = float(ts["dissipation_normal"][-1] - ts["dissipation_normal"][i0])
    dtn = float(ts["dissipation_tangential"][-1] - ts["dissipation_tangential"][i0])
    dk = float(ts["kinetic"][-1] - ts["kinetic"][i0])
    ds = float(ts["stored_normal"][-1] + ts["stored_tangential"][-1]
               - ts["stored_normal"][i0] - ts["stored_tangential"][i0])
    residual, relative = energy_residual(dw, dn, dtn, dk, ds)
    energy = {"interval_s": float(t[-1] - t[i0]), "gravity_work": dw, "dissipation_normal": dn,
              "dissipation_tangential": dtn, "kinetic_change": dk, "stored_change": ds,
              "residual": residual, "residual_relative": relative if t[-1] > t[i0] else None,
              "normal_fraction": dn / (dn + dtn) if dn + dtn > 0 and steady else None,
              "tangential_fraction": dtn / (dn + dtn) if dn + dtn > 0 and steady else None}
    intervals = {name: iv[name] for name in INTERVALS} if steady else {}
    g, d = cfg.chute.gravity, p.diameter
    vstar = math.sqrt(g * d) if g > 0 else math.nan
    summary = {
        "regime": "steady" if steady else ("undecided" if declared else st.regime),
        "steady_confirmed": None if check is None else bool(check["verdict"]),
        "stop_reason": st.stop_reason,
        "steady_from": st.steady_from if steady else None,
        "steady_detected_at": st.detected_at if steady else None,
        "particles": sim.n_mobile,
        "frozen_particles": int(sim.frozen.sum()),
        "sizes": sizes.summary(cfg.particles, 2.0 * sim.radius[~sim.frozen]),
        "materials": {"count": {name: int(np.count_nonzero((sim.species == a) & ~sim.frozen))
                                for a, name in enumerate(p.material_names)},
                      "contacts": p.contact_table()} if cfg.particles.materials else None,
        "steps": sim.step,
        "dt": sim.dt,
        "dt_over_contact_time": sim.dt / p.contact_time,
        "simulated_time": sim.time,
        # the run's wall clock over all its invocations (s); the kernels' share of it is stepping_time
        "wall_time": (timing := runner.timing())["total"] + runner._wall_before,
        "stepping_time": sim.wall_time,
        "particle_steps_per_second": sim.n_mobile * sim.step / max(sim.wall_time, 1e-12),
        "timing": timing,
        "mean_velocity": mean["mean_velocity"],
        "final_mean_velocity": final["mean_velocity"],
        "final": final,
        "intervals": intervals,
        "averaging": {**{k: avg[k] for k in AVERAGING},
                      "required": averaging_need(cfg.run, check), "slowest": check.get("slowest"),
                      "samples_asked": cfg.run.averaging_samples} if steady else None,
        "base_traction": {**(avg if steady else late)["base_traction"],
                          "window": [(avg if steady else late)["t_start"], (avg if steady else late)["t_end"]],
                          "over": "averaging window" if steady else "later half of the run"},
        "mass_flux": mean["mass_flux"],
        "flow_height": mean["flow_height"],
        "height_99": mean["height_99"],
        "contacts_per_particle": mean["contacts_per_particle"],
        "max_overlap": mean["max_overlap"],
        "kinetic_energy": {"translational": mean["kinetic_translational"],
                           "rotational": mean["kinetic_rotational"]},
        "energy": energy,
        "reduced": {
            "mean_velocity": mean["mean_velocity"] / vstar,
            "mass_flux": mean["mass_flux"] * d * d / (p.mass * vstar),
            "flow_height": mean["flow_height"] / d,
            "simulated_time": reduced_time(sim.time, d, g) if g > 0 else None,
            "steady_from": reduced_time(st.steady_from, d, g) if steady and g > 0 else None,
            "per_area": cfg.particles.per_area,
        },
        "evidence": {**st.evidence, "final_check": check, "revoked": st.revoked,
                     "declared_steady": None if not declared else
                     {"steady_from": st.steady_from, "detected_at": st.detected_at,
                      "confirmed": steady}},
        "base": runner._base_measures(),
        "tilt": None if not cfg.chute.tilted else {
            "protocol": {k: getattr(cfg.chute, k) for k in ("angle", "tilt_rate", "tilt_step", "tilt_every",
                                                           "tilt_to")},
            "event": st.tilt.get("event"), "angle": st.tilt.get("angle"),
            "time": st.tilt.get("time"), "final_angle": cfg.chute.angle_at(sim.time),
            "criterion": f"kinetic energy per sphere below (stopped) / above (started) {tilt.REST:g} m g d "
                         f"for {tilt.HOLD:g} sqrt(d/g); the angle at the first record of that state"},
        "config": cfg.model_dump(mode="json"),
        "provenance": provenance(),
    }
    return strict_json(summary)
