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
From 2.864 m/s the bed is **steady** from 13.4 s, shown at 61.6 s (the equivalence test over a 48 s window)
and stopped at 63.6 s; from 1 m/s the runner called it steady from 17.85 s at 36.3 s, and the run was stopped
there, during its averaging (its checkpoint is in `N20v1/`: `chuteflow resume` continues it). So the **regime**
does not depend on the start; the **speed** does: over [18 s, end] 2.845 [2.825, 2.866] m/s from 1 m/s and
2.589 [2.521, 2.657] m/s from 2.864 m/s, a difference of +0.256 +- 0.071 m/s (95 %), with both beds at
momentum balance (traction ratios 0.3058 and 0.3060 against tan 17 deg = 0.3057) and neither drifting (trends
-0.0018 +- 0.0039 and +0.0002 +- 0.0067 m/s^2). The slower state flows in surges (five excursions of
0.3-0.7 m/s above its median in 46 s, correlation time of U ~1 s); the faster one is a denser, quieter bed
(flow height 15.7 against 16.8 d; correlation time 0.3 s). Equal spheres in a cell five across crystallise,
and the start picks the crystal, as the 10 d cell showed (`start-independence.md`); with a spread of sizes the
two starts meet. The runs' own summaries average only the 2 s after the verdict (`run.averaging`), which at
this depth holds about one effective sample, so the summary of `N20/` has no intervals: the tables above are
over the whole steady window.

`N40/` is the 40 per d^2 bed (1,000 spheres, the study's start 4.816 m/s), stopped at 6.2 s (3.46 m/s and
still slowing); its checkpoint is there to be continued.
TAIL
} > docs/walton1993/deep-flows.md
