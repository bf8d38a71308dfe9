#!/bin/bash
# builds docs/walton1993/deep-flows.md from the long runs of the 20 per d^2 bed in the study's 5 d cell (issue 11,
# items 1-2): the runs are in docs/walton1993/deep/ (config, time series, checkpoint: `chuteflow resume DIR`
# continues one; copy it out of the checkout first)
cd "$(dirname "$0")/../.."
D=${DEEP:-docs/walton1993/deep}
FROM=${FROM:-10}
{
cat <<'HEAD'
# The 20 per d^2 bed in the 5 d cell, run long (issue 11, items 1-2)

The full study's 20 per d^2 cases (500 equal spheres, 5 d x 5 d cell, 17 deg, e = 0.85, mu = 0.4, K1 = 100 N/m,
dt = t_c/100, skin 0.2 d) ended "undecided" at their 14 s limit, from 2.864 m/s (the study's start, 1.25 x the
expected speed) and from 1 m/s (the start pair). Here the same two cases run on towards 100 s (`config.toml` in
each directory: the study's case with `run.duration = 100`), compared over [FROM s, end] by
`python docs/walton1993/start_independence.py` (block means of the study's statistics; the base traction ratio
-<F_x>/<F_z> against tan 17 deg = 0.3057 and the mean acceleration it implies). Rebuilt by
`FROM=18 bash docs/walton1993/deep_flows.sh`.

HEAD
python docs/walton1993/start_independence.py $D/N20v1 $D/N20 --from $FROM --trace 2.5 --label "20 per d^2, equal spheres, 5 d cell"
echo
python docs/walton1993/deep_surges.py $D/N20v1 $D/N20 --from $FROM
cat <<'TAIL'

Read with FROM = 18 (`FROM=18 bash docs/walton1993/deep_flows.sh`; both runs are steady from before 18 s).
From 2.864 m/s the bed is **steady** from 13.4 s, shown at 61.6 s (the equivalence test over a 48 s window);
from 1 m/s it is steady from 17.85 s, shown at 35.7 s. Each run then averaged until its window held 10
effective samples of its slowest tested series (issue 11 item 3; both runs were resumed for it from their
checkpoints, which had averaged a fixed 2 s): from 1 m/s over 35.7-42.7 s (tau_int 0.33 s, n_eff
10.7) 2.837 [2.807, 2.868] m/s, base traction ratio 0.3050 [0.3019, 0.3081]; from 2.864 m/s over 61.6-88.1 s
(tau_int 0.86 s, n_eff 15.5) 2.572 [2.470, 2.674] m/s, ratio 0.3042 [0.2985, 0.3098] (`summary.json` of each;
tan 17 deg = 0.3057 inside both). So the **regime** does not depend on the start; the **speed** does: over
[18 s, end] 2.844 [2.830, 2.858] m/s from 1 m/s and 2.587 [2.533, 2.641] m/s from 2.864 m/s, a difference of
+0.257 +- 0.056 m/s (95 %), with both beds at momentum balance and neither drifting (trends -0.0012 +- 0.0020
and +0.0001 +- 0.0026 m/s^2), and the summaries' own intervals are disjoint too. The slower state flows in
surges (eight excursions of 0.3-0.8 m/s above its median in 70 s, correlation time of U ~0.7 s); the faster
one is a denser, quieter bed (flow height 15.7 against 16.8 d; one excursion in 25 s, correlation time
0.3 s). Equal spheres in a cell five across crystallise, and the start picks the crystal, as the 10 d cell
showed (`start-independence.md`); with a spread of sizes the two starts meet. Issue 11 item 2 (the two
starts' intervals overlap) therefore does not hold for this monodisperse bed: what holds is the regime.

`N40/` is the 40 per d^2 bed (1,000 spheres, the study's start 4.816 m/s), stopped at 17.9 s: in 2 s blocks
from 6 s its mean velocity is 3.42, 3.35, 3.32, 3.25, 3.26, 3.26 m/s (slowing, then level over 12-17.5 s, too
short a level for a verdict at a correlation time of seconds); its checkpoint is there to be continued.
TAIL
} > docs/walton1993/deep-flows.md
