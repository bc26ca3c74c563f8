#!/bin/bash
# The authors' dribbling prototype, run as they ran it, beside fsrl's dribble.lua (issue 36,
# docs/results.md): their code at revision e52059d with e52059d.patch (why: README.md here),
# their mov.c compiled for Octave, RUNS runs of DRL-CA and of DRL-Ind (their finalTests/
# settings), each EPISODES episodes, run r seeded r. Writes OUT/{ca,ind}-run-NN.csv (one row per
# episode) and OUT/{ca,ind}.h5 (fsrl's curves format: trainer/curve_summary.py and
# trainer/plot_curves.py read it).
#
# usage: peer/dribbling/run.sh THESIS_DRL_GIT_DIR OUT [RUNS=5] [EPISODES=2000] [JOBS=2]
#   THESIS_DRL_GIT_DIR: a clone of github.com/dleottau/Thesis-DRL (its git directory)
#   PEER_PATCH=no_fa.patch: a further patch of this folder applied after e52059d.patch
#   PEER_APPROACHES="ca": the settings to run (default "ca ind")
# needs: apt-get install octave liboctave-dev python3-h5py python3-numpy
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=${1:?usage: run.sh THESIS_DRL_GIT_DIR OUT [RUNS] [EPISODES] [JOBS]}
out=${2:?usage: run.sh THESIS_DRL_GIT_DIR OUT [RUNS] [EPISODES] [JOBS]}
runs=${3:-5}
episodes=${4:-2000}
jobs=${5:-2}
mkdir -p "$out"
out=$(cd "$out" && pwd)
src="$out/src"
source "$here/prepare.sh"
# shellcheck disable=SC2086
prepare_source "$repo" "$src" ${PEER_PATCH:-}
one_run() {  # approach run: a private copy of the folder (each run saves into finalTests/)
  local approach=$1 run=$2 dir
  dir=$(mktemp -d "$out/work-XXXXXX")
  cp -r "$src/Dribbling" "$dir/"
  local csv
  csv=$(printf '%s/%s-run-%02d.csv' "$out" "$approach" "$run")
  (cd "$dir/Dribbling" && octave-cli -q --eval "approach='$approach'; run=$run; episodes=$episodes; out='$csv'; source('$here/run_peer.m');" \
     > "$csv.log" 2>&1)
  rm -rf "$dir"
  echo "$approach run $run: $(grep -o 'Fitness: [0-9.]*' "$csv.log" || echo failed, see "$csv.log")"
}
export -f one_run
export out src here episodes
for approach in ${PEER_APPROACHES:-ca ind}; do for run in $(seq 1 "$runs"); do echo "$approach $run"; done; done |
  xargs -P "$jobs" -L 1 bash -c 'one_run "$0" "$1"'
# Debian's Python, which has h5py (a python3 earlier on PATH may not).
py=$( [ -x /usr/bin/python3 ] && echo /usr/bin/python3 || echo python3 )
for approach in ${PEER_APPROACHES:-ca ind}; do
  case $approach in
    ca) label="DRL-CA (their MA1)" ;;
    *) label="DRL-Ind (their MA0)" ;;
  esac
  "$py" "$here/to_curves.py" "$out/$approach.h5" "$label" "$out"/"$approach"-run-*.csv
done
