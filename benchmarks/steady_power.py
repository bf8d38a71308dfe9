"""Error rates and power of the steady verdict under the runner's own looks, on synthetic series of known truth.

Each realisation is a mean velocity U(t) = U_inf + A exp(-t / tau_r) + AR(1) noise (U_inf = 0.8 m/s, A = 30 %
of U_inf: a bed started 1.3x its speed; noise sd 3 % of U_inf with tau_int 0.15 s; a sample every 0.01 s,
as ``output.timeseries_interval``) and its kinetic energy K = N m U^2 (1 + 0.2) / 2.  The series is shown,
one sample more at each look, to ``runner.look`` -- the function the runner calls after every chunk, with
its verdict, averaging, confirmation over the whole steady span and revocation -- with the default run
settings (``run.steady_window`` 0.5 s, ``run.averaging`` 2 s, ``run.averaging_samples`` 10, stop_early), up
to ``--duration``.  At the end the mean velocity's interval is built as the summary builds it
(``measure.averages.steady_averages`` over [detected_at, end] with the slowest series' tau_int).

False verdicts, per relaxation time tau_r, of the verdict a run ends with (declared, averaged and confirmed,
after any revocations; the first declarations' rate is printed beside, as "first"):
- **premature** (issue 37's definition): a "steady" whose tested window starts where the relaxation left,
  A exp(-t_0 / tau_r), exceeds the drift tolerance (``rel_tol`` = 10 % of U_inf);
- **biased** (issue 42's): a run that ends "averaged" while the relaxation left at its averaging window's
  start, A exp(-t_avg / tau_r), exceeds the half-width of the interval it reports for U;
- **missed**: the reported interval does not contain U_inf.
The sequential method: every look is an intersection-union test at alpha = 0.05 (``measure.steady``), and a
verdict stands only if a held-out confirmation over the whole steady span, after at least ``run.averaging``
of new samples, passes again (else it is revoked and the test starts over): a confirmation window, with the
relaxation bounded from a fit over the whole run at each look (``steady.relaxation_bound``).

    python benchmarks/steady_power.py                      # 500 realisations at each tau_r (hours)
    python benchmarks/steady_power.py --realisations 40    # a quick look
Pass: <= 5 % premature, biased and missed at every tau_r (the 95 % Wilson upper bound is printed beside).
"""

from __future__ import annotations

import argparse
import math
import time
import types

import numpy as np
from scipy.signal import lfilter

from chuteflow.measure.averages import AVERAGED, steady_averages
from chuteflow.measure.steady import RegimeDetector
from chuteflow.runner import look, look_state

D, MASS, G, ANGLE, N = 1e-3, 1.492e-6, 9.8, 17.0, 500
DT = 0.01
U_INF, AMP, SD, TAU_INT = 0.8, 0.3 * 0.8, 0.03 * 0.8, 0.15
RUN = types.SimpleNamespace(steady_window=0.5, averaging=2.0, averaging_samples=10, stop_early=True,
                            min_duration=None)


def series(rng, tau_r: float, duration: float, amp: float = AMP, sd: float = SD,
           tau_int: float = TAU_INT) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(1, int(round(duration / DT)) + 1) * DT
    g = 2.0 * tau_int / DT  # inefficiency of the AR(1): (1 + phi) / (1 - phi)
    phi = (g - 1.0) / (g + 1.0)
    e = rng.standard_normal(t.size) * sd * math.sqrt(1.0 - phi * phi)
    e[0] = rng.standard_normal() * sd
    noise = lfilter([1.0], [1.0, -phi], e)
    relax = amp * np.exp(-t / tau_r) if math.isfinite(tau_r) else 0.0 * t
    return t, U_INF + relax + noise


def realisation(rng, tau_r: float, duration: float, amp: float, sd: float = SD, tau_int: float = TAU_INT) -> dict:
    t, u = series(rng, tau_r, duration, amp, sd, tau_int)
    k = 0.5 * N * MASS * u * u * 1.2
    det = RegimeDetector(RUN.steady_window, diameter=D, mass=MASS, gravity=G, angle=ANGLE)
    st = look_state()
    first = None
    averaging_steps = int(round(RUN.averaging / DT))
    revoked = 0
    for end in range(10, t.size + 1):
        event = look(det, st, t[:end], u[:end], k[:end], N, None, step=end, time=float(t[end - 1]), dt=DT,
                     run=RUN, averaging_steps=averaging_steps)
        if event == "declared" and first is None:
            first = (st.steady_from, st.detected_at)
        revoked += event == "revoked"
        if st.finished:
            break
    # the relaxation left at an instant, in size (a bed started below its speed relaxes from beneath)
    relax = (lambda at: abs(amp) * math.exp(-at / tau_r)) if math.isfinite(tau_r) else (lambda at: 0.0)
    out = {"first": first, "revoked": revoked, "reason": st.stop_reason, "end": float(t[end - 1]),
           "premature_first": first is not None and relax(first[0]) > det.rel_tol * U_INF,
           "premature": st.stop_reason == "averaged" and relax(st.steady_from) > det.rel_tol * U_INF}
    if st.stop_reason == "averaged":
        check = det.confirm(t[:end], u[:end], k[:end], N, st.steady_from, None)
        data = {name: u[:end] for name in AVERAGED}
        data.update(dissipation_normal=np.arange(end, dtype=float), dissipation_tangential=np.arange(end) * 3.0,
                    base_force_x=-0.3 + 0 * u[:end], base_force_z=1.0 + 0 * u[:end])
        avg = steady_averages(t[:end], data, st.detected_at, angle=ANGLE, gravity=G,
                              correlation_time=check.get("slowest_correlation_time"))
        iv = avg["intervals"]["mean_velocity"]
        out.update(averaged=True, detected_at=st.detected_at, half_width=iv["half_width"], mean=iv["mean"],
                   biased=relax(st.detected_at) > iv["half_width"],
                   missed=not (iv["low"] <= U_INF <= iv["high"]))
    else:
        out.update(averaged=False, biased=False, missed=False)
    return out


def wilson_upper(k: int, n: int, z: float = 1.645) -> float:
    """One-sided 95 % upper bound of a binomial proportion (Wilson score)."""
    if n == 0:
        return math.nan
    p = k / n
    c = p + z * z / (2 * n) + z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return c / (1 + z * z / n)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--realisations", type=int, default=500)
    ap.add_argument("--taus", type=float, nargs="+", default=[0.1, 0.3, 1.0, 3.0, 10.0])
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated time (s) per realisation; default max(40 s (run.duration), 8 tau_r)")
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--no-stationary", action="store_true", help="leave out the stationary row (A = 0)")
    ap.add_argument("--amplitude", type=float, default=None,
                    help="A / U_inf (default 0.3: a bed started 1.3x its speed; negative: started below it)")
    ap.add_argument("--noise", type=float, default=None, help="the noise's sd / U_inf (default 0.03)")
    ap.add_argument("--tau-int", type=float, default=TAU_INT,
                    help="the noise's integrated correlation time (s, default 0.15)")
    args = ap.parse_args(argv)
    # the defaults are the module's constants themselves (the quoted runs' series, bit for bit)
    amp_set = AMP if args.amplitude is None else args.amplitude * U_INF
    sd = SD if args.noise is None else args.noise * U_INF
    tau_int = args.tau_int
    print(f"steady verdict under the runner's looks: U = {U_INF} + {amp_set:.3g} exp(-t/tau_r) + AR(1) "
          f"(sd {sd:.3g} m/s, tau_int {tau_int} s), {args.realisations} realisations per row")
    print("| tau_r (s) | run (s) | declared | first premature | averaged | premature (<= 5 %) | biased (<= 5 %) "
          "| missed (<= 5 %) | revoked | median first detection (s) | median end (s) | median half-width (m/s) "
          "| wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    ok = True
    for tau_r in [*args.taus, *([] if args.no_stationary else [math.inf])]:
        rng = np.random.default_rng([args.seed, int(min(tau_r, 1e6) * 1000)])
        duration = args.duration or max(40.0, 8.0 * tau_r if math.isfinite(tau_r) else 40.0)
        amp = amp_set if math.isfinite(tau_r) else 0.0
        t0 = time.perf_counter()
        rows = [realisation(rng, tau_r, duration, amp, sd, tau_int) for _ in range(args.realisations)]
        wall = time.perf_counter() - t0
        n = len(rows)
        declared = sum(r["first"] is not None for r in rows)
        first_premature = sum(r["premature_first"] for r in rows)
        averaged = [r for r in rows if r["averaged"]]
        premature = sum(r["premature"] for r in averaged)
        biased = sum(r["biased"] for r in averaged)
        missed = sum(r["missed"] for r in averaged)
        det_t = [r["first"][1] for r in rows if r["first"] is not None]
        hw = [r["half_width"] for r in averaged]

        def pct(k, m):
            return f"{k}/{m} = {100 * k / m:.1f} % (<= {100 * wilson_upper(k, m):.1f} %)" if m else "-"

        label = f"{tau_r:g}" if math.isfinite(tau_r) else "none (stationary)"
        m = len(averaged)
        ends = [r["end"] for r in averaged]
        print(f"| {label} | {duration:g} | {declared}/{n} | {pct(first_premature, n)} | {m}/{n} | "
              f"{pct(premature, m)} | {pct(biased, m)} | {pct(missed, m)} | {sum(r['revoked'] for r in rows)} | "
              f"{np.median(det_t) if det_t else math.nan:.3g} | {np.median(ends) if ends else math.nan:.3g} | "
              f"{np.median(hw) if hw else math.nan:.3g} | {wall:.0f} |", flush=True)
        ok &= premature <= 0.05 * max(m, 1) and biased <= 0.05 * max(m, 1) and missed <= 0.05 * max(m, 1)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
