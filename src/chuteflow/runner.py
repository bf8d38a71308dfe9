"""One case from config to output directory: the job behind ``chuteflow run`` and ``chuteflow resume``.

The run advances in chunks of one time-series interval.  After each chunk it records the time series,
asks the regime detector for a verdict, and, at their own intervals, adds profiles (to the cumulative
average once steady state is found), writes snapshots and checkpoints.  It ends when steady state has
been averaged long enough (at least ``run.averaging`` seconds and ``run.averaging_samples`` effective samples
of the slowest tested series, ``config.Run``), when the regime is clearly accelerating or arrested
(``run.stop_early``), or at ``run.duration``.  Chunk boundaries are fixed multiples of the interval from
step 0, so a resumed run sees exactly the steps an uninterrupted one does.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import threading
import time
from pathlib import Path

import numba
import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn

from . import __version__, resources, rundir, sizes, tilt
from ._kernel_cache import compile_log
from .config import Config, step_count
from .errors import ChuteflowError
from .io import checkpoint
from .io.atomic import append_text, write_text
from .io.dump import EXTRA_COLUMNS
from .io.netcdf import write_dataset
from .io.snapshots import SnapshotWriter
from .jsonable import default as json_default
from .measure import ProfileAccumulator, Profiles, RegimeDetector, Snapshot, TimeSeries
from .measure.profiles import blocks_dataset
from .measure.timeseries import layer_arrays
from .runstate import LookState, RunProgress
from .simulation import Simulation, load_checkpoint
from .summary import averaging_need

CHECKPOINT = rundir.CHECKPOINT
LOG = rundir.LOG
#: a thermo line (console and log.txt) every this many time-series intervals (0.1 s by default)
THERMO_EVERY = 10
THERMO_HEADER = (f"{'time_s':>10} {'v_mean_m/s':>11} {'kinetic_J':>11} {'contacts':>9} {'overlap/d':>10} "
                 f"{'p-steps/s':>10}  state")
#: the averaging window's profiles are also kept in consecutive blocks, so that a profile measure (e.g. the
#: shear-layer depth) gets an interval from its block values: blocks of run.averaging / PROFILE_BLOCKS s at
#: first; once there are 2 PROFILE_BLOCKS_MAX of them, pairs merge and the length doubles (so a long window
#: keeps 16-32 equal blocks); ``profile_blocks.nc`` regroups them into the time series' B interval blocks
PROFILE_BLOCKS = 8
PROFILE_BLOCKS_MAX = 16
#: steps timed on the run's threads and as many on one, when run.threads exceeds the idle cores
PROBE_STEPS = 20





_STOP: list[int | None] = [None]


def request_stop(signum: int) -> None:
    """Stop every runner of this process at its next chunk's end, as the signal ``signum`` would (each writes a
    checkpoint and raises :class:`Interrupted`): how an ensemble run's main thread stops its case threads."""
    _STOP[0] = signum


class Interrupted(ChuteflowError):
    """The run was stopped by a signal after writing a checkpoint."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum


def write_json_atomic(path: Path, data: dict) -> None:
    write_text(path, json.dumps(data, indent=2, default=json_default, allow_nan=False))


def detector(cfg) -> RegimeDetector:
    """The regime detector of a run of ``cfg`` (its steady window, spheres, gravity, angle, and the flat base's
    friction, against which an accelerating bed is judged)."""
    p = cfg.resolved()
    return RegimeDetector(cfg.run.steady_window, diameter=p.diameter, mass=p.mass, gravity=cfg.chute.gravity,
                          angle=cfg.chute.angle, friction=p.base.friction if cfg.base.kind == "flat" else None)


def look_state() -> LookState:
    """The part of a run's state that ``look`` reads and writes, as a run starts."""
    return LookState()


def look(detector: RegimeDetector, st: LookState, times, mean_velocity, kinetic, n_mobile: int, layers, *,
         step: int, time: float, dt: float, run, averaging_steps: int, confirm=None) -> str | None:
    """One look of a run at its series (every chunk): the regime test until a verdict, then the looks at the
    steady span, which end the averaging or revoke the verdict.  Updates ``st`` (the run's state: regime,
    evidence, steady_from, detected_at, detected_step, averaging_until, revoked, finished, stop_reason) and
    returns the event: "declared", "revoked", "averaged", "stopped" (accelerating or arrested) or None.
    ``confirm``: the test over the steady span (default ``detector.confirm`` from ``st.steady_from``).
    ``benchmarks/steady_power.py`` shows synthetic series to this same function."""
    if st.steady_from is None:
        det = detector.compute(times, mean_velocity, kinetic, n_mobile, layers)
        st.regime = det.regime
        st.evidence = det.evidence
        if det.regime == "steady":
            st.steady_from = det.steady_from
            st.detected_at = det.detected_at
            st.detected_step = step
            st.averaging_until = None
            return "declared"
        if det.stop and run.stop_early:
            st.finished = True
            st.stop_reason = det.regime
            return "stopped"
        return None
    if step - st.detected_step < averaging_steps or \
            (st.averaging_until is not None and time < st.averaging_until - 1e-9 * dt):
        return None
    # a look at the steady span: the test over [steady_from, now] and the window its slowest series needs; a
    # window still too short is looked at again once it has the length this look asked for
    check = confirm() if confirm is not None else \
        detector.confirm(times, mean_velocity, kinetic, n_mobile, st.steady_from, layers)
    need = averaging_need(run, check)
    # run.min_duration: a steady state averaged earlier goes on being confirmed until then
    shortest = run.min_duration or 0.0
    if check["verdict"] and time - st.detected_at >= need - 0.5 * dt and run.stop_early \
            and time >= shortest - 0.5 * dt:
        st.finished = True
        st.stop_reason = "averaged"
        return "averaged"
    if check["verdict"]:  # look again when it is long enough, but at least 25 % later (few looks; with
        # stop_early = false a run averaged long enough goes on to run.duration)
        st.averaging_until = st.detected_at + max(need, 1.25 * (time - st.detected_at))
        return None
    # the steady state declared at detected_at did not survive its averaging window: revoke it and test
    # again (the evidence keeps the record)
    st.revoked.append({"steady_from": st.steady_from, "detected_at": st.detected_at,
                                         "revoked_at": time, "limiting": check.get("limiting")})
    st.steady_from = st.detected_at = st.detected_step = None
    st.averaging_until = None
    st.regime = "undecided"
    return "revoked"


class Runner:
    """Drives a :class:`Simulation` with its observers and writes the run directory."""

    def __init__(self, sim: Simulation, out: Path, state: RunProgress | None = None):
        self.sim = sim
        self.out = out
        # wall clock of this invocation (s): measurements and output, each timed where it happens
        # (``_clocked``); the stepping and rebuilds from the Simulation's clocks, from these marks on
        self._clock = {"start": time.perf_counter(), "wall": sim.wall_time, "rebuilds": sim.rebuild_time,
                       "measurements": 0.0, "output": 0.0}
        cfg, p = sim.config, sim.params
        o = cfg.output
        dt = sim.dt
        self.chunk = max(1, int(round(o.timeseries_interval / dt)))
        self.angle = cfg.chute.angle  # the inclination over the current interval (deg)
        self._tilt()
        self.profile_every = max(1, int(round(o.profile_interval / (self.chunk * dt))))
        self.snapshot_every = None if o.snapshot_interval is None else \
            max(1, int(round(o.snapshot_interval / (self.chunk * dt))))
        self.checkpoint_every = None if o.checkpoint_interval is None else \
            max(1, int(round(o.checkpoint_interval / (self.chunk * dt))))
        self.max_steps = cfg.run.steps if cfg.run.steps is not None else step_count(cfg.run.duration, dt)
        self.averaging_steps = step_count(cfg.run.averaging, dt)
        self.writer = SnapshotWriter(out, p.length, p.width, dump=o.dump, vtu=o.vtu, periodic_y=p.periodic[1])
        if state is None:
            mobile = ~sim.frozen
            top = float((sim.pos[mobile, 2] + sim.radius[mobile]).max()) if mobile.any() else p.diameter
            self.state = RunProgress(
                series=TimeSeries((p.length, p.period_y), o.timeseries_interval, sim.base_plane,
                                  area=p.length * p.width),
                accumulator=ProfileAccumulator(), z_top=top + 2 * p.diameter)
        else:
            self.state = state
        self.profiles = Profiles(self.state.z_top, o.bin_width, diameter=p.diameter, order=o.order)
        self.first_block_length = cfg.run.averaging / PROFILE_BLOCKS
        self.detector = detector(cfg)
        self._signal: int | None = None
        self._wall_before = float(self.state.wall_clock or 0.0)
        self._first_step = sim.step  # this invocation's first step (its rate gives time_left)

    # ---- the loop ----------------------------------------------------------------------------------
    def run(self, progress: Progress | None = None, task=None) -> dict:
        sim, st = self.sim, self.state
        # signal handlers belong to the main thread; a case thread of an ensemble run (sweep.case.ensemble_main)
        # is stopped through request_stop by the main thread's handler instead.  Installed before the start's
        # kernel compiles, so that a SIGTERM there stops the run at its first chunk with a checkpoint
        main = threading.current_thread() is threading.main_thread()
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)} if main else {}
        try:
            if sim.step == 0 and st.chunks == 0:
                self._observe(initial=True)
            self._thermo(progress, header=True)
            with self._clocked("measurements"):
                # the profile kernels (q6 among them) at the start, where a first run's compile log shows them,
                # not at the steady verdict, where their compile froze the display for 10-20 s
                self._profile(Snapshot.from_simulation(sim))
            idle = self._idle_cores_if_too_few()
            while not st.finished:
                n = min(self.chunk, self.max_steps - sim.step)
                if n <= 0:
                    st.finished = True
                    st.stop_reason = "duration"
                    break
                if sim.config.chute.tilted:
                    n = min(n, self.chunk - sim.step % self.chunk)  # up to the next step of the angle grid
                    self._tilt()
                if idle is not None:
                    n -= self._probe_threads(n, idle, progress)
                    idle = None
                sim.run(steps=n)
                st.chunks += 1
                if not np.isfinite(sim.pos).all():
                    raise ChuteflowError("the simulation became unstable (non-finite positions); reduce run.dt")
                self._observe()
                with self._clocked("measurements"):
                    self._decide()
                if progress is not None:
                    self._report(progress, task)
                if st.chunks % THERMO_EVERY == 0 or st.finished:
                    self._thermo(progress)
                if self.checkpoint_every and st.chunks % self.checkpoint_every == 0 and not st.finished:
                    with self._clocked("output"):
                        self.save_checkpoint()
                        self.write_series()  # timeseries.nc can be opened (and plotted) while the run goes on
                if self._signal is None and _STOP[0] is not None:
                    self._signal = _STOP[0]
                if self._signal is not None:
                    self.save_checkpoint()
                    name = signal.Signals(self._signal).name
                    raise Interrupted(f"stopped by {name} at t = {sim.time:.4g} s (step {sim.step}); "
                                      f"checkpoint written: resume with `chuteflow resume {self.out}`",
                                      self._signal)
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        with self._clocked("output"):
            self.save_checkpoint()
        return self.finish()

    def _idle_cores_if_too_few(self) -> int | None:
        """The idle cores, when ``run.threads`` asks for more threads than there are (the step cost is then
        measured at the start, :meth:`_probe_threads`); else None."""
        from .threads import idle_cores

        n = numba.get_num_threads()
        if self.sim.config.run.threads is None or n <= 1 or self.sim.config.run.engine != "cpu":
            return None
        idle = idle_cores()
        return idle if n > idle else None

    def _probe_threads(self, n: int, idle: int, progress: Progress | None) -> int:
        """Time :data:`PROBE_STEPS` steps on the run's threads and as many on one (a run's bits do not depend on
        its thread count, nor on how its steps are split), and warn with the cost (above the progress bar and in
        log.txt); returns the steps taken."""
        sim, k = self.sim, min(PROBE_STEPS, n // 2)
        if k < 1:
            return 0
        threads = numba.get_num_threads()
        t0 = time.perf_counter()
        sim.run(steps=k)
        t1 = time.perf_counter()
        numba.set_num_threads(1)
        try:
            sim.run(steps=k)
        finally:
            numba.set_num_threads(threads)
        t2 = time.perf_counter()
        many, one = (t1 - t0) / k, (t2 - t1) / k
        text = (f"warning: run.threads = {threads} on {idle} idle core{'s' if idle != 1 else ''}: a step took "
                f"{many * 1e3:.3g} ms on {threads} threads against {one * 1e3:.3g} ms on 1 ({many / one:.3g}x) "
                f"over {k} steps each; a thread on a busy core stalls every step: give run.threads = {idle} or "
                "leave it unset (the idle cores are then used)")
        append_text(self.out / LOG, f"# {text}\n")
        if progress is not None:
            progress.console.print(text, highlight=False, markup=False, soft_wrap=True)
        return 2 * k

    def _on_signal(self, signum, frame) -> None:
        self._signal = signum

    @contextlib.contextmanager
    def _clocked(self, part: str):
        """Add the wall clock of the block to ``part`` of this invocation's ``timing``."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self._clock[part] += time.perf_counter() - t0

    def _observe(self, initial: bool = False) -> None:
        sim, st = self.sim, self.state
        c = st.chunks
        with self._clocked("measurements"):
            snap = Snapshot.from_simulation(sim)
            st.series.record(**snap.series_args(), angle=self.angle)
            if st.steady_from is not None and c % self.profile_every == 0:
                self._profile(snap)
                st.accumulator.add(self.profiles, sim.time)
                self._add_block(sim.time)
        if self.snapshot_every and (initial or c % self.snapshot_every == 0):
            with self._clocked("output"):
                self._snapshot()

    def _add_block(self, time: float) -> None:
        """Add the current profiles to their block of the averaging window (see PROFILE_BLOCKS_MAX)."""
        st = self.state
        blocks = st.profile_blocks
        # the length is fixed when the window's first block starts, so a resume with another run.averaging
        # keeps the blocks equal
        length = st.profile_block_length = st.profile_block_length or self.first_block_length

        def index() -> int:
            return max(int((time - st.detected_at) / length * (1 - 1e-9)), 0)

        b = index()
        while b >= 2 * PROFILE_BLOCKS_MAX:  # every block before b is complete: merge pairs
            while len(blocks) < 2 * PROFILE_BLOCKS_MAX:
                blocks.append(ProfileAccumulator())
            blocks[:] = [ProfileAccumulator.merged(blocks[i:i + 2]) for i in range(0, len(blocks), 2)]
            length = st.profile_block_length = 2.0 * length
            b = index()
        while len(blocks) <= b:
            blocks.append(ProfileAccumulator())
        blocks[b].add(self.profiles, time)

    def _profile(self, snap: Snapshot) -> None:
        """The instantaneous profiles of a snapshot (per-size concentrations for a polydisperse bed)."""
        part = self.sim.config.particles
        extra = {}
        if part.polydisperse:
            index, names = sizes.species(part, 2.0 * snap.radii)
            extra = dict(species=index, species_count=len(names))
        self.profiles.compute(**snap.profile_args(), **extra)

    def _snapshot(self) -> None:
        sim, o = self.sim, self.sim.config.output
        state = sim.state
        if o.dump_columns:
            values = sim.contact_state()
            state = dataclasses.replace(state, **{EXTRA_COLUMNS[c][0]: values[EXTRA_COLUMNS[c][0]]
                                                  for c in o.dump_columns})
        self.writer.write(state, sim.step, sim.time, sim.contact_table() if o.contact_dump else None)

    def _decide(self) -> None:
        sim, st, cfg = self.sim, self.state, self.sim.config
        ts = st.series
        if cfg.chute.tilted:
            self._decide_tilt()
            return
        event = look(self.detector, st, ts.times, ts["mean_velocity"], ts["kinetic"], sim.n_mobile,
                     layer_arrays(ts), step=sim.step, time=sim.time, dt=sim.dt, run=cfg.run,
                     averaging_steps=self.averaging_steps, confirm=self._confirm)
        if event in ("declared", "revoked"):
            st.accumulator.reset()  # cumulative averages start at steady state
            st.profile_blocks = []
            st.profile_block_length = None

    def _base_measures(self) -> dict:
        """The base's roughness (d_base / d, the areal fraction of the plane its spheres cover) and what the
        flow does at it: the basal slip velocity (mass-weighted u_x of the 1 d slab above the base's top) and
        that slab's solids fraction, from the cumulative profile (the averaging window if steady)."""
        sim, p, cfg = self.sim, self.sim.params, self.sim.config
        n_base = int(sim.frozen.sum())
        top = p.base_diameter if n_base else 0.0
        out = {"kind": cfg.base.kind, "diameter_ratio": p.base_diameter / p.diameter if n_base else None,
               "coverage": cfg.base.coverage if n_base else None, "spheres": n_base,
               "areal_fraction": n_base * math.pi * (0.5 * p.base_diameter) ** 2 / (p.length * p.width),
               "slip_velocity": None, "basal_solids_fraction": None, "basal_slab": [top, top + p.diameter]}
        acc = self.state.accumulator
        if acc.samples:
            prof = acc.average
            z = np.asarray(prof.z)
            sel = (z >= top) & (z < top + p.diameter)
            w = np.asarray(prof.density)[sel]
            if sel.any() and w.sum() > 0:
                out["slip_velocity"] = float((np.nan_to_num(np.asarray(prof.velocity)[sel, 0]) * w).sum() / w.sum())
                out["basal_solids_fraction"] = float(np.asarray(prof.solids_fraction)[sel].mean())
        return out

    def _tilt(self) -> None:
        """Set the tilt protocol's angle for the interval that holds the current step.  The angle changes on a
        fixed grid of steps (multiples of one time-series interval from step 0), so a resumed or re-chunked
        run sees it change at the same steps."""
        sim = self.sim
        if sim.config.chute.tilted:
            self.angle = sim.config.chute.angle_at(sim.step // self.chunk * self.chunk * sim.dt)
            sim.set_angle(self.angle)

    def _decide_tilt(self) -> None:
        """A tilted run has no steady state to find: it ends when the flow stops or starts (chuteflow.tilt)."""
        sim, st, cfg = self.sim, self.state, self.sim.config
        p, ch = sim.params, cfg.chute
        t = tilt.watch(st.tilt, time=sim.time, angle=self.angle, kinetic=st.series.latest["kinetic"],
                       n=sim.n_mobile, mass=p.mass, diameter=p.diameter, gravity=ch.gravity,
                       lowering=ch.lowering)
        if t.get("event"):
            st.finished = True
            st.stop_reason = f"tilt: the flow {t['event']} at {t['angle']:.4g} deg (t = {t['time']:.4g} s)"
            st.regime = "arrested" if t["event"] == "stopped" else "undecided"

    def _confirm(self) -> dict:
        """The steady test over the whole steady span [steady_from, now]."""
        ts, st = self.state.series, self.state
        return self.detector.confirm(ts.times, ts["mean_velocity"], ts["kinetic"], self.sim.n_mobile,
                                     st.steady_from, layer_arrays(ts))

    def _thermo(self, progress: Progress | None, header: bool = False) -> None:
        """A LAMMPS-style thermo line (time, mean velocity, kinetic energy, contacts, largest overlap / d,
        particle-steps/s, regime state) appended to log.txt and shown above the progress bar."""
        sim, st = self.sim, self.state
        if header:
            text = f"# chuteflow {__version__}: {sim.n_mobile} spheres, dt = {sim.dt:.4g} s, from t = " \
                   f"{sim.time:.4g} s\n{THERMO_HEADER}"
        else:
            r = st.series.latest
            rate = sim.n_mobile * sim.step / max(sim.wall_time, 1e-9)
            state = self.state_text()
            text = (f"{sim.time:10.4f} {r['mean_velocity']:11.5g} {r['kinetic']:11.5g} {r['contacts']:9.0f} "
                    f"{r['max_overlap'] / sim.params.diameter:10.4g} {rate:10.3g}  {state}")
        append_text(self.out / LOG, text + "\n")
        if progress is not None and not progress.disable:
            progress.console.print(text, highlight=False, markup=False)

    def write_series(self) -> None:
        ts = self.state.series
        tsd = ts.to_dataset()
        tsd.attrs.update(regime=self.state.regime, steady_from_s=_nan(self.state.steady_from),
                         running=int(not self.state.finished))
        write_dataset(tsd, self.out / "timeseries.nc")

    def state_text(self) -> str:
        """What is known of the regime, for the thermo lines and the progress bar: the window under test until
        the verdict, then when it was shown (and, once finished, why the run stopped)."""
        st = self.state
        if st.steady_from is not None:
            text = f"steady from {st.steady_from:.4g} s: shown at {st.detected_at:.4g} s"
            if not st.finished:
                text += ", averaging"
        elif st.regime in ("accelerating", "arrested"):
            text = st.regime
        else:
            t0 = (st.evidence or {}).get("steady", {}).get("from")
            text = f"testing the window from {t0:.4g} s" if isinstance(t0, float) and math.isfinite(t0) \
                else "undecided"
        if st.finished:
            text += f" (stop: {st.stop_reason})"
        return text

    def time_left(self) -> float | None:
        """An upper bound of the wall time to ``run.duration`` (s; the run may stop earlier) from the rate
        measured over this invocation's steps, None before it is measured."""
        sim, c = self.sim, self._clock
        steps = sim.step - self._first_step
        spent = time.perf_counter() - c["start"]
        if steps <= 0 or spent <= 0:
            return None
        return (self.max_steps - sim.step) * spent / steps

    def _report(self, progress: Progress, task) -> None:
        sim, st = self.sim, self.state
        rate = sim.n_mobile * sim.step / max(sim.wall_time, 1e-9)
        v = st.series.latest["mean_velocity"]
        left = self.time_left()
        eta = "" if left is None else f"  <= {_clock(left)} to run.duration"
        progress.update(task, completed=sim.step, total=self.max_steps,
                        status=f"t = {sim.time:.3f} s  <v> = {v:.3f} m/s  {rate:.3g} p-steps/s  {self.state_text()}"
                               f"{eta}")

    # ---- outputs -----------------------------------------------------------------------------------
    def save_checkpoint(self) -> Path:
        st = self.state
        st.wall_clock = self._wall_before + time.perf_counter() - self._clock["start"]
        arrays, scalars = st.saved()
        return checkpoint.save(self.sim, self.out / CHECKPOINT, observers={"runner": arrays},
                               meta={"runner": scalars})

    @staticmethod
    def state_from_checkpoint(sim: Simulation, observers: dict, meta: dict, where: str) -> RunProgress:
        """The runner state that :meth:`save_checkpoint` wrote, validated field by field."""
        p, o = sim.params, sim.config.output
        scalars = meta.get("runner") if isinstance(meta, dict) else None
        return RunProgress.from_saved(observers.get("runner"), scalars, where, box=(p.length, p.period_y),
                                      interval=o.timeseries_interval, base_plane=sim.base_plane,
                                      area=p.length * p.width)

    def finish(self) -> dict:
        sim, st, cfg, p = self.sim, self.state, self.sim.config, self.sim.params
        self._clock["finish"] = time.perf_counter()
        self.write_series()
        acc = st.accumulator
        if acc.samples == 0:
            snap = Snapshot.from_simulation(sim)
            self._profile(snap)
            acc.add(self.profiles, sim.time)
        pds = acc.to_dataset()
        pds.attrs.update(diameter=p.diameter, steady_from=_nan(st.steady_from), regime=st.regime)
        if "species" in pds.coords:
            pds = pds.assign_coords(species=sizes.species_names(cfg.particles))
        write_dataset(pds, self.out / "profiles.nc")
        summary = self.summary()
        blocks = [b for b in st.profile_blocks if b.samples]
        groups = (summary.get("averaging") or {}).get("blocks") or PROFILE_BLOCKS
        if len(blocks) > groups:  # the time series' interval blocks, so both kinds of interval rest on the same
            blocks = [ProfileAccumulator.merged([blocks[i] for i in part])
                      for part in np.array_split(np.arange(len(blocks)), groups)]
        if blocks:
            bds = blocks_dataset(blocks)
            bds.attrs.update(diameter=p.diameter, steady_from=_nan(st.steady_from), regime=st.regime,
                             description="time-averaged profiles of consecutive blocks of the averaging window")
            write_dataset(bds, self.out / "profile_blocks.nc")
        self._snapshot()
        write_json_atomic(self.out / "summary.json", summary)
        if cfg.output.plots:
            from .plots import plot_run

            plot_run(self.out)
        return summary

    def timing(self) -> dict:
        """Where this invocation's wall clock went (s; a resumed run: since its resume), as LAMMPS's timing
        breakdown at the end of a run: ``stepping`` (the kernels), ``rebuilds`` (the neighbour lists and the
        forces after each; None on the GPU engine, which rebuilds on the device inside its stepping),
        ``measurements`` (the time series, profiles, q6 and the regime tests after each chunk), ``output``
        (checkpoints, snapshots and the files written so far, up to this summary; the plots after it are not
        counted), ``other`` (the rest: progress and thermo lines, Python between chunks), with each one's
        ``share`` of ``total``."""
        c, sim = self._clock, self.sim
        now = time.perf_counter()
        total = now - c["start"]
        gpu = sim.config.run.engine == "gpu"
        rebuilds = None if gpu else sim.rebuild_time - c["rebuilds"]
        stepping = sim.wall_time - c["wall"] - (rebuilds or 0.0)
        output = c["output"] + (now - c["finish"] if "finish" in c else 0.0)
        parts = {"stepping": stepping, "rebuilds": rebuilds, "measurements": c["measurements"], "output": output}
        parts["other"] = total - sum(v for v in parts.values() if v is not None)
        return {"total": total, **parts,
                "share": {k: v / total if v is not None and total > 0 else None for k, v in parts.items()}}

    def summary(self) -> dict:
        """The run's summary (:func:`chuteflow.summary.build`)."""
        from .summary import build

        return build(self)

def _nan(x):
    return math.nan if x is None else float(x)


def _clock(seconds: float) -> str:
    """h:mm:ss."""
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}"


def _progress(console: Console, quiet: bool) -> Progress:
    # no TimeRemainingColumn: its rate follows the bar's total, which is the cap (run.duration); the status
    # gives the bound from the measured step rate (Runner.time_left)
    return Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                    TextColumn("{task.fields[status]}"), console=console, disable=quiet, transient=True)


def _banner(sim: Simulation, console: Console, what: str) -> None:
    cfg, p = sim.config, sim.params
    until = f"{cfg.run.steps} steps (run.steps; run.duration is then ignored)" if cfg.run.steps is not None \
        else f"{cfg.run.duration or 0:g} s"
    console.print(
        f"chuteflow {__version__} {what}: {sim.n_mobile} spheres ({cfg.particles.per_area:g}/d^2), "
        f"{cfg.chute.angle:g} deg, {cfg.contact.normal}/{cfg.contact.tangential}, dt = {p.dt:.3g} s = "
        f"{p.dt / p.contact_time:.3g} t_c (t_c = {p.contact_time:.3g} s), up to {until}, "
        f"{numba.get_num_threads()} thread{'s' if numba.get_num_threads() > 1 else ''}", highlight=False)
    ch = cfg.chute
    if ch.tilted:
        how = f"at {ch.tilt_rate:+g} deg/s" if ch.tilt_rate is not None else \
            f"in steps of {ch.tilt_step:+g} deg every {ch.tilt_every:g} s"
        console.print(f"tilt: from {ch.angle:g} to {ch.tilt_to:g} deg {how}; the run ends when the flow "
                      f"{'stops' if ch.lowering else 'starts'} (chuteflow.tilt)", highlight=False)
    if cfg.run.threads is not None and cfg.run.threads > numba.config.NUMBA_NUM_THREADS:
        console.print(f"run.threads = {cfg.run.threads} clamped to {numba.config.NUMBA_NUM_THREADS} (the cores numba "
                      "may use: NUMBA_NUM_THREADS)", highlight=False, markup=False)


def _drive(runner: Runner, console: Console, quiet: bool) -> dict:
    t0 = time.perf_counter()
    with _progress(console, quiet) as progress:
        task = progress.add_task("simulating", total=runner.max_steps, status="", completed=runner.sim.step)
        summary = runner.run(progress, task)
    iv = summary.get("intervals", {}).get("mean_velocity")
    if summary["mean_velocity"] is not None and iv and iv.get("half_width") is not None:
        speed = f"mean velocity {iv['mean']:.4g} +- {iv['half_width']:.2g} m/s (95 %)"
    elif summary["mean_velocity"] is not None:
        speed = f"mean velocity {summary['mean_velocity']:.4g} m/s"
    else:
        speed = f"final velocity {summary['final_mean_velocity']:.4g} m/s (no steady average)"
    trac = summary.get("base_traction") or {}
    if trac.get("ratio") is not None:
        speed += f", base traction {trac['ratio']:.4g} vs tan(theta) {trac['tan_theta']:.4g}"
    console.print(
        f"done: {summary['regime']} ({summary['stop_reason']}), {runner.sim.step} steps in "
        f"{time.perf_counter() - t0:.1f} s, {speed} -> {runner.out}", highlight=False)
    tm = summary["timing"]
    console.print("time: " + ", ".join(f"{k} {tm[k]:.3g} s ({100 * v:.1f} %)" for k, v in tm["share"].items()
                                       if v is not None) + " (summary.json: timing)", highlight=False)
    return summary


def run_case(cfg: Config, out: Path | str, quiet: bool = False, console: Console | None = None,
             overwrite: bool = False) -> dict:
    """Run ``cfg`` into the directory ``out`` (refused if it holds a run, unless ``overwrite``: see
    :mod:`chuteflow.rundir`); returns the summary."""
    console = console or Console(stderr=True, quiet=quiet)
    out = rundir.check_out(out)
    cfg.resolved()  # refuse bad input before anything is written
    resources.check_simulation(cfg)
    resources.check_run(cfg)
    rundir.existing_run(out, overwrite)  # refuse before the (slow) set-up
    say = _sayer(console)
    with compile_log(say):
        say(f"placing {cfg.resolved().count} spheres and loading the kernels")
        sim = Simulation(cfg)
        with rundir.lock(out, notice=say):
            out = rundir.prepare(out, overwrite=overwrite)
            _banner(sim, console, "run")
            write_text(out / "config.toml", cfg.to_toml())
            return _drive(Runner(sim, out), console, quiet)


def _sayer(console: Console):
    """A plain line on ``console`` (no markup, no wrapping)."""
    return lambda text: console.print(text, highlight=False, markup=False, soft_wrap=True)


def _reopen(runner: Runner, where: str) -> None:
    """Continue a finished run where its new limits leave something to do, else say exactly why not."""
    st, sim, run = runner.state, runner.sim, runner.sim.config.run
    reason, t = st.stop_reason, f"t = {sim.time:.4g} s"
    if runner.max_steps <= sim.step:
        raise ChuteflowError(f"the run in {where!r} ended at {t} ({reason}); run.duration = {run.duration:g} s "
                             "leaves nothing to continue: give a longer run.duration")
    if reason == "duration":
        st.finished = False  # a longer duration continues a run that had simply run out of time
    elif reason == "averaged" and sim.step - st.detected_step < runner.averaging_steps:
        st.finished = False  # a longer run.averaging averages the same steady state for longer
        st.averaging_until = None
    elif reason == "averaged" and sim.time - st.detected_at < \
            (need := averaging_need(sim.config.run, runner._confirm())) - 0.5 * sim.dt:
        # a run of an older version, or a larger run.averaging_samples: the window its slowest series needs
        st.finished = False
        st.averaging_until = st.detected_at + need
    elif reason == "averaged":
        averaged = (sim.step - st.detected_step) * sim.dt
        raise ChuteflowError(f"the run in {where!r} ended at {t} after averaging its steady state for "
                             f"{averaged:.4g} s; run.averaging = {run.averaging:g} s and run.averaging_samples = "
                             f"{run.averaging_samples} ask for no more: give a longer run.averaging (or more "
                             "run.averaging_samples) to average longer")
    else:
        raise ChuteflowError(f"the run in {where!r} stopped at {t} as {reason} (run.stop_early): it has no steady "
                             "state to continue; run it again with run.stop_early = false to follow it longer")


def resume_case(out: Path, overrides: list[str] | None = None, quiet: bool = False,
                console: Console | None = None) -> dict:
    """Continue the run in ``out`` from its checkpoint (optionally with a new run.duration)."""
    console = console or Console(stderr=True, quiet=quiet)
    out = Path(out)
    if not out.is_dir():
        raise ChuteflowError(f"run directory {str(out)!r} does not exist")
    say = _sayer(console)
    with rundir.lock(out, notice=say), compile_log(say):
        sim, observers, meta = load_checkpoint(out / CHECKPOINT, overrides)
        state = Runner.state_from_checkpoint(sim, observers, meta, str(out / CHECKPOINT))
        runner = Runner(sim, out, state)
        if state.finished:
            _reopen(runner, str(out))
        rundir.write_manifest(out)  # a run of an older chuteflow, without one, is a run: its checkpoint says so
        write_text(out / "config.toml", sim.config.to_toml())  # the config as it now runs: files agree
        _banner(sim, console, f"resume at t = {sim.time:.4g} s")
        return _drive(runner, console, quiet)
