#!/bin/bash
# Runs the deep study (issue 38) one case after another, each to its cap (cases/<name>/config.toml, written
# by make_cases.py), into $STUDY (default ~/chuteflow-studies/walton1993-deep), outside the checkout:
#   taskset -c 1 bash docs/walton1993/deep/run_study.sh            # pinned to one core, in the background
# Rerun it after any stop: a finished case is skipped, a started one resumes from its checkpoint (bit for bit).
# CHUTEFLOW_SRC: the chuteflow source tree to run (default: this checkout's src/); a copy of a fixed commit
# keeps a study of days independent of the work going on in the checkout.
set -u
HERE="$(cd "$(dirname "$0")" && pwd)"
STUDY=${STUDY:-$HOME/chuteflow-studies/walton1993-deep}
SRC=${CHUTEFLOW_SRC:-$HERE/../../../src}
export PYTHONPATH="$SRC" NUMBA_NUM_THREADS=${NUMBA_NUM_THREADS:-1}
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$STUDY/.numba-cache}
mkdir -p "$STUDY"
CASES=${CASES:-$(python -c "import sys; sys.path.insert(0, '$HERE'); import make_cases as m; print(' '.join(r[0] for r in m.RUNS))")}
for name in $CASES; do
  dir="$STUDY/$name"
  cap=$(python -c "import sys, tomllib; print(tomllib.load(open(sys.argv[1], 'rb'))['run']['duration'])" \
        "$HERE/cases/$name/config.toml")
  # done: ran to its duration, and that duration is the case's cap (a raised cap continues the run)
  if [ -f "$dir/summary.json" ] && python - "$dir" "$cap" <<'PY'
import json, sys, tomllib
s = json.load(open(f"{sys.argv[1]}/summary.json"))
ran = tomllib.load(open(f"{sys.argv[1]}/config.toml", "rb"))["run"]["duration"]
sys.exit(0 if s.get("stop_reason") == "duration" and ran >= float(sys.argv[2]) else 1)
PY
  then echo "$(date -Is) $name: done"; continue; fi
  if [ -f "$dir/checkpoint.h5" ]; then
    echo "$(date -Is) $name: resume to $cap s"
    python -m chuteflow resume "$dir" --set "run.duration=$cap" --quiet >> "$STUDY/$name.console" 2>&1
  else
    echo "$(date -Is) $name: start"
    python -m chuteflow run "$HERE/cases/$name/config.toml" --out "$dir" --overwrite --quiet >> "$STUDY/$name.console" 2>&1
  fi
  echo "$(date -Is) $name: exit $?"
done
