#!/bin/sh
# Decisions of a cross-built fsrl-runtime (run under qemu-user) against a reference build's
# (x86-64), bit for bit: every action and every Q-value (printed with 9 significant digits, which
# round-trip a float exactly) of models of all five kernels, a centralized layout (the wide-row
# path) and the shipped model, over the same states; and each model's golden examples pass there.
# Usage: compare_decisions.sh REFERENCE_CLI CLI SHIPPED_MODEL WORKDIR
set -eu
ref=$(readlink -f "$1") cli=$(readlink -f "$2") shipped=$(readlink -f "$3") work=$4
unset FSRL_PLUGIN_PATH  # each program takes the plugins built beside it
rm -rf "$work" && mkdir -p "$work" && cd "$work"

# States over the paper's layout and 10 % beyond each range, from a fixed integer generator (the
# same file on every machine), plus every centre and window edge of rho.
awk 'BEGIN {
  x = 12345
  for (i = 0; i < 4000; i++) {
    x = (x * 1103515245 + 12345) % 2147483648; r = x / 2147483648
    x = (x * 1103515245 + 12345) % 2147483648; g = x / 2147483648
    x = (x * 1103515245 + 12345) % 2147483648; p = x / 2147483648
    printf "%.17g,%.17g,%.17g,%d\n", -80 + 960 * r, -84 + 168 * g, -108 + 216 * p, i % 2
  }
  for (i = 0; i <= 28; i++) printf "%.17g,0,0,%d\n", i * 800 / 28, i % 2
}' > states.csv

cat > centralized.json <<'JSON'
{"state": [{"name": "rho", "unit": "mm", "min": 0, "max": 800, "cores": 15},
           {"name": "gamma", "unit": "deg", "min": -70, "max": 70, "cores": 11},
           {"name": "phi", "unit": "deg", "min": -90, "max": 90, "cores": 13},
           {"name": "phaseType", "values": 2}],
 "agents": [{"name": "vx", "unit": "mm/s", "min": 0, "max": 120, "actions": 5},
            {"name": "vy", "unit": "mm/s", "min": -70, "max": 70, "actions": 5},
            {"name": "vtheta", "unit": "deg/s", "min": -30, "max": 30, "actions": 4}],
 "centralized": true}
JSON

models="$shipped"
seed=1
for kernel in gaussian gaussian3sigma epanechnikov cosine triangular; do
  "$ref" make-model -o "$kernel.h5" --kernel "$kernel" --seed "$seed" --golden 64 > /dev/null
  models="$models $work/$kernel.h5"
  seed=$((seed + 1))
done
"$ref" make-model -o centralized.h5 --layout centralized.json --kernel triangular --seed 9 > /dev/null
models="$models $work/centralized.h5"

n=0
for model in $models; do
  name=$(basename "$model" .h5)
  "$cli" check "$model" > "check-$name.txt"
  "$ref" decide "$model" --q -i states.csv > "ref-$name.csv"
  "$cli" decide "$model" --q -i states.csv > "got-$name.csv"
  if ! cmp -s "ref-$name.csv" "got-$name.csv"; then
    echo "decisions differ for $model (reference left, this build right):" >&2
    diff "ref-$name.csv" "got-$name.csv" | head -5 >&2
    exit 1
  fi
  n=$((n + 1))
done
echo "$n models x $(wc -l < states.csv) states: every action and Q-value identical to the reference's"
