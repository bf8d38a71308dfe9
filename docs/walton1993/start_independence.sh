#!/bin/bash
# builds docs/walton1993/start-independence.md from the two pairs of runs (issue 11, item 2)
cd "$(dirname "$0")/../.."
S=~/chuteflow-studies
{
cat <<'HEAD'
# Start independence of the 20 per d^2 bed (issue 11, item 2)

Walton (1993, section 1) starts each bed "slightly faster than the expected steady-state speed". The issue asks
that the verdict not depend on the start: the 20 per d^2 bed (2,000 spheres, Walton's 10 d cell, 17 deg,
e = 0.85, mu = 0.4, K1 = 100 N/m, dt = t_c/100) from 1 m/s and from 3 m/s should end in the same regime with
mean velocities whose 95 % intervals overlap. Two pairs of runs, each compared over a late window by
`python docs/walton1993/start_independence.py RUN_A RUN_B --from T` (block means of the study's statistics;
the base traction ratio -<F_x>/<F_z> against tan 17 deg = 0.3057 and the mean acceleration it implies,
positive = speeding up): equal spheres (`~/chuteflow-studies/start-independence/v1, v3`, run.sh there) and a
spread of sizes, uniform in [0.8 d, 1.2 d] (`~/chuteflow-studies/poly-start/v1, v3`, `examples/polydisperse.toml`
is the 3 m/s one). Every run is resumable (`run.sh`); the tables are this command's output, rebuilt by
rerunning it.

## Equal spheres: two long-lived states

HEAD
python docs/walton1993/start_independence.py $S/start-independence/v1 $S/start-independence/v3 --from 4 --trace 1 --label "20 per d^2, equal spheres, 10 d cell"
cat <<'MID'

The start from 1 m/s overshoots to ~3.1-3.3 m/s and stays there; the start from 3 m/s falls to ~2.4-2.5 m/s
and stays there, for 10 s and more. Both are crystalline plugs (Steinhardt q6 with the ten Wolde criterion,
`measure/order.py`, cutoff 1.2 d, on the snapshots): at 10 s 92 and 94 % of the spheres above 4 d are
crystal-like (78 and 83 % of all). The basal 4 d were 75 and 37 % crystal-like at 5 s and are 16 and 28 % at
10 s, so the basal layer's order moves and is not what keeps the two apart; what persists is the fast state's
denser bed (flow height 17.0 against 17.8 d) sliding faster at the base (2.6 against 2.0 m/s in the bottom
layer). The block intervals rest on n_eff ~ 1 (the mean velocity wanders on a time scale of
the window), so they are not a valid 95 % statement about each run's long-time mean; but the two series never
cross in [4 s, end]. Start independence is not shown for equal spheres: the verdict depends on the start,
through the crystal the start lets form. Walton (section 3): "all of the spheres ... are exactly the same
size", which makes such crystals "more pronounced than would be typical".

## A spread of sizes: the two starts close in from both sides

MID
python docs/walton1993/start_independence.py $S/poly-start/v1 $S/poly-start/v3 --from ${POLY_FROM:-12} --trace 1 --label "20 per d^2, uniform sizes in [0.8 d, 1.2 d], 10 d cell"
cat <<'TAIL'

Over [12 s, 24 s] the two means are 1.412 [1.317, 1.506] and 1.489 [1.464, 1.514] m/s: the 95 % intervals
overlap and their difference, -0.077 +- 0.098 m/s, holds 0 (over [6 s, 12 s] it was -0.14 +- 0.13 m/s and
excluded 0); the two series cross and end together (1.489 and 1.490 m/s at 24 s). Both beds are at momentum
balance: traction ratios 0.3040 and 0.3054 against tan 17 deg = 0.3057 (implied accelerations +0.016 and
+0.003 m/s^2). What is still not shown is the regime: both runs are "undecided" at 24 s, not "steady". Their
mean velocity wanders by 0.05-0.1 m/s on a time scale of seconds, so a 12 s window holds about one
correlation time (n_eff ~ 1) where the equivalence test asks for ten, and the block intervals above, from four
blocks with n_eff ~ 1, are no valid 95 % statement about each run's long-time mean either (the fitted trends,
+0.009 and -0.005 m/s^2, have no interval for the same reason). A steady verdict for this bed needs a window
of about ten correlation times, ~100 s of flow: ~6 h per run on one core of this machine (2.4e6
particle-steps/s). What the spread of sizes changed against equal spheres: the gap between the starts fell
from 1.3 m/s at 1 s to below the runs' resolution (equal spheres: 0.6-1.1 m/s from 2 s on, never closing);
no sphere is crystal-like at 4 s or at 12 s (the same q6 test, cutoff 1.2 d and 1.35 d), where equal spheres
were 78-83 %; and the bed flows at 1.4-1.5 m/s, not 2.4-3.1: without the crystalline plug the deep bed is
about half as fast (the same shape: the bottom layer slides, 1.27 and 1.34 m/s, and the three above move
together 0.15-0.2 m/s faster). So with a spread of sizes the two starts reach one state within the runs'
resolution (what item 2 asks of the means), but "the same regime" is "undecided" for both.
`tests/test_slow.py::test_start_independence_of_the_20_per_d2_bed[polydisperse]` (16 s, stop_early) is the
issue's test on this bed; it has not been run to its end.
TAIL
} > docs/walton1993/start-independence.md
