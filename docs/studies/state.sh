#!/bin/bash
# Carries long studies' resumable state through the repository, for studies that outlive the machine they run on.
#   bash docs/studies/state.sh save      # study folders -> docs/studies/state/<study>/ (then commit it)
#   bash docs/studies/state.sh restore   # docs/studies/state/<study>/ -> study folders missing there
# A study folder is one that `chuteflow reproduce ... --out`, `chuteflow sweep` or deep/run_study.sh writes into,
# under $STUDIES (default ~/chuteflow-studies); STUDY_NAMES lists the ones carried. What is carried is what a
# resume reads: case.json, config.toml, manifest.json, summary.json, log.txt, the time series, the profiles and
# the checkpoint (a run resumes from it bit for bit, and a finished one that ran out of time continues from it).
# Snapshots, dumps and lock files are left behind: the first two are outputs, and a lock would hold a run that is
# no longer running.  A run that ended at its verdict (summary.json's stop_reason other than "duration") goes
# on no further, so its checkpoint and time series stay behind too (its summary holds the verdict's evidence),
# and so does one held to a run.min_duration (a horizon of its own, never continued); one that ran out of time
# keeps both, for a continuation. `save` writes a folder anew (rsync --delete semantics by hand) so that a case that has
# since moved on replaces its older state; unchanged files are unchanged blobs for git.
set -eu
HERE="$(cd "$(dirname "$0")" && pwd)"
STATE="$HERE/state"
STUDIES=${STUDIES:-$HOME/chuteflow-studies}
STUDY_NAMES=${STUDY_NAMES:-walton1993-full walton1993-deep silbert2001-full}
KEEP=(case.json config.toml manifest.json summary.json log.txt run.json sweep.json error.txt
      timeseries.nc profiles.nc profile_blocks.nc checkpoint.h5)

copy_kept() {  # copy_kept SRC DEST: the kept files of SRC's tree into DEST, the same relative paths
  local src=$1 dest=$2 f rel
  (cd "$src" && for k in "${KEEP[@]}"; do find . -path ./snapshots -prune -o -path '*/snapshots' -prune \
     -o -name "$k" -type f -print; done) | sort | while read -r f; do
    rel=${f#./}
    mkdir -p "$dest/$(dirname "$rel")"
    cp -p "$src/$rel" "$dest/$rel"
  done
  find "$dest" -name summary.json -print0 | while IFS= read -r -d '' f; do
    if python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))
sys.exit(s.get("stop_reason") == "duration" and (s.get("config") or {}).get("run", {}).get("min_duration") is None)' "$f"
    then rm -f "$(dirname "$f")/checkpoint.h5" "$(dirname "$f")/timeseries.nc"; fi
  done
}

case ${1:-} in
  save)
    for name in $STUDY_NAMES; do
      [ -d "$STUDIES/$name" ] || continue
      tmp=$(mktemp -d "$STATE.$name.XXXX")
      copy_kept "$STUDIES/$name" "$tmp"
      rm -rf "${STATE:?}/$name" && mkdir -p "$STATE" && mv "$tmp" "$STATE/$name"
      echo "$name: $(find "$STATE/$name" -name summary.json | wc -l) finished records," \
           "$(find "$STATE/$name" -name checkpoint.h5 | wc -l) checkpoints, $(du -sh "$STATE/$name" | cut -f1)"
    done ;;
  restore)
    for name in $STUDY_NAMES; do
      [ -d "$STATE/$name" ] || continue
      if [ -e "$STUDIES/$name" ]; then echo "$name: $STUDIES/$name exists, left as it is"; continue; fi
      mkdir -p "$STUDIES" && cp -rp "$STATE/$name" "$STUDIES/$name"
      echo "$name: restored to $STUDIES/$name"
    done ;;
  *) echo "usage: bash $0 save|restore" >&2; exit 2 ;;
esac
