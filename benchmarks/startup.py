"""Start-up time of ``chuteflow run``: from a fresh process to the first step, with numba's disk cache warm.

    python benchmarks/startup.py                   # the built-in default case; target: later runs <= 2 s
    python benchmarks/startup.py --runs 5 --set run.threads=1
    python benchmarks/startup.py --fresh-cache     # a cold start first (empty NUMBA_CACHE_DIR in /tmp);
                                                   # target: <= 60 s to the first step, <= 800 MB peak

Each run is a new Python process running the real CLI, ``chuteflow run [CONFIG] [--set ...] --out TMP
--quiet``, instrumented from outside the package (nothing in ``src/`` is changed): the process records when
it starts, how long the imports take, ``Config.from_toml``, ``Simulation.__init__`` (the initial state,
neighbour list and first forces), the runner's set-up (output directory, observers, the initial
observation) and, at the first call of the compiled step loop ``run_steps`` (the run's own build of it,
``engine.kernels``), the loading of that kernel from the cache (or its compilation).  It stops the moment the
first step would begin.  Time spent in numba's
``Dispatcher.compile`` (a cache load when the cache is warm, a compilation when it is cold) is counted
separately in every phase, with the names of any kernel that was compiled rather than loaded.

The first run warms the cache (if it was not already warm); the target applies to the later ones: the
figures printed are the median and the best of ``--runs`` of them.  The clock starts in the parent just
before the child is spawned, so interpreter start-up counts.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 2.0  # a warm start, to the first step (s)
COLD_TARGET_S = 60.0  # a cold start (empty kernel cache), to the first step (s)
COLD_TARGET_MB = 800.0  # its peak resident memory (MB)


def _probe() -> None:
    """Child side: run the CLI with the instrumentation; print RESULT json at the first step and exit."""
    t_probe = time.time()
    t0 = float(os.environ["CHUTEFLOW_STARTUP_T0"])
    marks: dict = {"interpreter": t_probe - t0}
    t = time.perf_counter()
    import numba
    from numba.core import dispatcher as _disp

    import chuteflow.cli as cli
    import chuteflow.config as config_mod
    import chuteflow.engine as engine_mod
    import chuteflow.runner  # noqa: F401  (imported lazily by `chuteflow run`)
    import chuteflow.simulation as sim_mod

    marks["import"] = time.perf_counter() - t
    state = {"depth": 0, "jit": 0.0, "compiled": [], "loaded": 0}
    orig_compile = _disp.Dispatcher.compile

    def compile_(self, sig):
        state["depth"] += 1
        hits = sum(self._cache_hits.values())
        misses = sum(self._cache_misses.values())
        start = time.perf_counter()
        try:
            return orig_compile(self, sig)
        finally:
            state["depth"] -= 1
            if state["depth"] == 0:
                state["jit"] += time.perf_counter() - start
            if sum(self._cache_misses.values()) > misses:
                state["compiled"].append(self.py_func.__module__ + "." + self.py_func.__qualname__)
            elif sum(self._cache_hits.values()) > hits:
                state["loaded"] += 1

    _disp.Dispatcher.compile = compile_
    phase = {"start": time.perf_counter(), "jit": 0.0}

    def close(name):
        now = time.perf_counter()
        jit = state["jit"] - phase["jit"]
        marks[name] = now - phase["start"] - jit
        marks[name + "_jit"] = jit
        phase["start"], phase["jit"] = now, state["jit"]

    orig_from_toml = config_mod.Config.from_toml.__func__

    def from_toml(cls, *a, **k):
        phase["start"], phase["jit"] = time.perf_counter(), state["jit"]
        try:
            return orig_from_toml(cls, *a, **k)
        finally:
            close("config")

    config_mod.Config.from_toml = classmethod(from_toml)
    orig_init = sim_mod.Simulation.__init__

    def init(self, *a, **k):
        phase["start"], phase["jit"] = time.perf_counter(), state["jit"]
        orig_init(self, *a, **k)
        close("initial_state")

    sim_mod.Simulation.__init__ = init
    real_kernels = engine_mod.kernels

    def kernels(ids, parallel=True, side_walls=True):
        """The run's own build of the step loop (engine.kernels), its run_steps replaced by the probe."""
        from types import SimpleNamespace

        k = real_kernels(ids, parallel, side_walls)
        return SimpleNamespace(run_steps=partial_probe(k.run_steps), compute_forces=k.compute_forces)

    def partial_probe(real_run_steps):
        return lambda *args: run_steps(real_run_steps, *args)

    def run_steps(real_run_steps, *args):
        close("runner_setup")
        sig = tuple(numba.typeof(a) for a in args)
        start = time.perf_counter()
        real_run_steps.compile(sig)
        marks["run_steps_load"] = time.perf_counter() - start
        marks["first_step_at"] = time.time() - t0
        marks["numba_compiled"] = state["compiled"]
        marks["numba_loaded"] = state["loaded"]
        marks["threads"] = numba.get_num_threads()
        import resource

        marks["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux
        print("RESULT " + json.dumps(marks), flush=True)
        os._exit(0)

    engine_mod.kernels = kernels  # engine() binds the run's build when the Simulation first steps
    sys.argv = ["chuteflow"] + json.loads(os.environ["CHUTEFLOW_STARTUP_ARGS"])
    cli.main()
    print("RESULT " + json.dumps({"error": "the run ended before its first step"}), flush=True)


def one_run(cli_args: list[str], env: dict) -> dict:
    env = dict(env)
    env["CHUTEFLOW_STARTUP_ARGS"] = json.dumps(cli_args)
    env["CHUTEFLOW_STARTUP_T0"] = repr(time.time())
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--probe"], capture_output=True, text=True,
                          env=env)
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            out = json.loads(line[len("RESULT "):])
            if "error" in out:
                raise RuntimeError(out["error"] + "\n" + proc.stderr[-3000:])
            return out
    raise RuntimeError(f"start-up probe failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")


COLUMNS = [("interpreter", "python start"), ("import", "imports"), ("config", "config"),
           ("initial_state", "initial state"), ("runner_setup", "runner set-up"), ("jit", "numba load/compile"),
           ("other", "other"), ("first_step_at", "total to 1st step")]


def summarize(m: dict) -> dict:
    jit = sum(v for k, v in m.items() if k.endswith("_jit")) + m.get("run_steps_load", 0.0)
    row = {k: m.get(k, 0.0) for k, _ in COLUMNS if k not in ("jit", "other")}
    row["jit"] = jit
    row["other"] = row["first_step_at"] - sum(v for k, v in row.items() if k != "first_step_at")
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", default=None, help="TOML config (default: the built-in default case)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="override, as for chuteflow run")
    ap.add_argument("--runs", type=int, default=3, help="timed runs after the first (default 3)")
    ap.add_argument("--fresh-cache", action="store_true",
                    help="use an empty NUMBA_CACHE_DIR, so the first run is a cold start")
    ap.add_argument("--json", type=Path, default=None, help="also write the results to this file")
    ap.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.probe:
        _probe()
        return 0
    env = dict(os.environ)
    tmp = Path(tempfile.mkdtemp(prefix="chuteflow-startup-"))
    if args.fresh_cache:
        env["NUMBA_CACHE_DIR"] = str(tmp / "numba-cache")
    rows = []
    for k in range(args.runs + 1):
        cli_args = ["run"] + ([args.config] if args.config else []) + sum((["--set", s] for s in args.sets), [])
        cli_args += ["--out", str(tmp / f"run{k}"), "--quiet"]
        m = one_run(cli_args, env)
        r = summarize(m)
        r["compiled"] = m["numba_compiled"]
        r["loaded"] = m["numba_loaded"]
        r["threads"] = m["threads"]
        r["peak_mb"] = m.get("peak_mb", float("nan"))
        rows.append(r)
    head = "run   " + " ".join(f"{label:>14}" for _, label in COLUMNS) + "  kernels"
    print(f"chuteflow start-up (seconds), {' '.join(['chuteflow'] + cli_args[:-3])}"
          f"{' (fresh numba cache)' if args.fresh_cache else ''}, {rows[0]['threads']} numba threads")
    print(head)
    print("-" * len(head))
    for k, r in enumerate(rows):
        what = f"{r['loaded']} loaded" + (f", {len(r['compiled'])} COMPILED" if r["compiled"] else "") + \
            f", peak {r['peak_mb']:.0f} MB"
        print(f"{'1st' if k == 0 else k + 1:<5} " + " ".join(f"{r[key]:>14.3f}" for key, _ in COLUMNS) + f"  {what}")
    if args.fresh_cache:
        cold = rows[0]
        ok = cold["first_step_at"] <= COLD_TARGET_S and cold["peak_mb"] <= COLD_TARGET_MB
        print(f"\ncold start (empty kernel cache): {cold['first_step_at']:.1f} s to the first step, peak "
              f"{cold['peak_mb']:.0f} MB (targets <= {COLD_TARGET_S:g} s, <= {COLD_TARGET_MB:g} MB): "
              f"{'PASS' if ok else 'FAIL'}")
    later = rows[1:]
    if later:
        totals = [r["first_step_at"] for r in later]
        med, best = statistics.median(totals), min(totals)
        print(f"\nsecond and later runs: median {med:.2f} s, best {best:.2f} s to the first step "
              f"(target < {TARGET_S:g} s): {'PASS' if med < TARGET_S else 'FAIL'}")
        compiled = sorted({c for r in later for c in r["compiled"]})
        if compiled:
            print("kernels compiled (not loaded from the cache) in a later run: " + ", ".join(compiled))
        split = {key: statistics.median(r[key] for r in later) for key, _ in COLUMNS}
        print("median split: " + ", ".join(f"{label} {split[key]:.2f} s" for key, label in COLUMNS[:-1]))
    try:
        load = os.getloadavg()
        print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    except OSError:
        pass
    shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        args.json.write_text(json.dumps(dict(runs=rows, target_s=TARGET_S), indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
