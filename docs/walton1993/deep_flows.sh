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
`bash docs/walton1993/deep_flows.sh`.

HEAD
python docs/walton1993/start_independence.py $D/N20v1 $D/N20 --from $FROM --trace 2.5 --label "20 per d^2, equal spheres, 5 d cell"
echo
python docs/walton1993/deep_surges.py $D/N20v1 $D/N20 --from $FROM
} > docs/walton1993/deep-flows.md
