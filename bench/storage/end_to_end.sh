#!/usr/bin/env bash
# The end-to-end effect of the impact layout and of the pending block size: each building traced
# (and its photon maps built) with the default settings, then with a given alternative, on copies
# of one generated database. Prints one Markdown table row per run:
#   | building | setting | trace s | maps s | data.mdb MiB | impacts |
#
# usage: bench/storage/end_to_end.sh CELLAR WORKDIR PHOTONS_PER_LIGHT PRESET... -- SETTING...
#   SETTING is a quoted list of `cellar trace` options, "default" for none, e.g.
#   bench/storage/end_to_end.sh build/cellar /tmp/e2e 20000 zbuilding octagon -- default \
#       "--impact-layout quantized16 --impact-blocks lz4" "--block-photons 1000"
# Runs are sequential and use every core; trace and maps times are wall clock (the machine's
# load average is printed first: compare runs of one invocation only).
set -euo pipefail
cellar=$1 work=$2 photons=$3
shift 3
presets=()
while [[ $# -gt 0 && $1 != -- ]]; do presets+=("$1"); shift; done
[[ $# -gt 0 ]] && shift
settings=("$@")
[[ ${#settings[@]} -eq 0 ]] && settings=(default)
mkdir -p "$work"
echo "<!-- $(uname -n), $(nproc) cores, load average: $(cut -d' ' -f1-3 /proc/loadavg), photons per light $photons -->"
echo "| building | setting | trace s | maps s | data.mdb MiB | impacts |"
echo "|---|---|---|---|---|---|"
for preset in "${presets[@]}"; do
  base="$work/$preset"
  [[ -f $base/data.mdb ]] || "$cellar" generate --preset "$preset" "$base" >/dev/null
  for setting in "${settings[@]}"; do
    db="$work/run-$preset"
    rm -rf "$db" && mkdir -p "$db" && cp "$base/data.mdb" "$db/"
    opts=()
    [[ $setting != default ]] && read -r -a opts <<<"$setting"
    t0=$(date +%s.%N)
    "$cellar" trace "$db" --photons-per-light "$photons" --sync none "${opts[@]}" >"$db.trace.log" 2>&1
    t1=$(date +%s.%N)
    "$cellar" maps "$db" >"$db.maps.log" 2>&1
    t2=$(date +%s.%N)
    impacts=$("$cellar" stats "$db" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["totals"]["impacts"])')
    mib=$(( $(stat -c %s "$db/data.mdb") / 1048576 ))
    printf '| %s | %s | %.1f | %.1f | %s | %s |\n' "$preset" "$setting" "$(echo "$t1 - $t0" | bc)" \
      "$(echo "$t2 - $t1" | bc)" "$mib" "$impacts"
  done
done
