#!/bin/bash
# fsrl's scripted dribbler (scripts/dribble_common.lua's rule on rho, gamma, phi) in the
# authors' world: their code at e52059d with e52059d.patch and scripted.patch, the rule's
# parameters swept from their start (scripted.m), on the state and on their table's nodes.
# Writes OUT/scripted.csv and prints the best setting of each.
#
# usage: peer/dribbling/run_scripted.sh THESIS_DRL_GIT_DIR OUT [EPISODES=5] [SEED=1]
# needs: apt-get install octave liboctave-dev
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=${1:?usage: run_scripted.sh THESIS_DRL_GIT_DIR OUT [EPISODES] [SEED]}
out=${2:?usage: run_scripted.sh THESIS_DRL_GIT_DIR OUT [EPISODES] [SEED]}
episodes=${3:-5}
seed=${4:-1}
mkdir -p "$out"
out=$(cd "$out" && pwd)
src="$out/src"
source "$here/prepare.sh"
prepare_source "$repo" "$src" scripted.patch
(cd "$src/Dribbling" && octave-cli -q --eval "episodes=$episodes; seed=$seed; out='$out/scripted.csv'; source('$here/scripted.m');" \
   > "$out/scripted.log" 2>&1)
for nodes in 0 1; do
  [ "$nodes" = 0 ] && what="on the state" || what="on the table's nodes"
  sort -t, -k5 -g "$out/scripted.csv" | awk -F, -v n="$nodes" -v w="$what" '$1 == n {
    printf "best %s: near %d mm, touch %d mm/s, gain %d: fitness %.2f, speed %.1f %%, faults %.1f %%, goals %.0f %%\n",
           w, $2, $3, $4, $5, $6, $7, 100 * $8; exit }'
done
