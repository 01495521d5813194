#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# fuzz-campaign.sh [HOURS] [TARGET...] — a long fuzzing campaign (hours, any machine), beside
# CI's 30 s smoke run. Splits HOURS (default 4) evenly over the targets (default: all of them),
# in rounds of at most 20 minutes per target, so every target gets time even if the campaign
# is stopped early. Corpora grow across rounds and campaigns in build-fuzz/campaign/<target>;
# crash inputs land in build-fuzz/campaign/artifacts (copy them to fuzz/corpus/<target>/
# regression-* and add a regression test). Prints executions per target per round and a total.
#   scripts/fuzz-campaign.sh 8                       # 8 hours, every target
#   scripts/fuzz-campaign.sh 1 fuzz_urdf fuzz_bvh    # 1 hour, two targets
set -euo pipefail
cd "$(dirname "$0")/.."
hours=${1:-4}
shift || true
targets="$*"
if [ -z "$targets" ]; then
  for f in fuzz/*_fuzzer.cc fuzz/service/*_fuzzer.cc; do n=${f##*/}; targets+=" fuzz_${n%_fuzzer.cc}"; done
fi
n=$(wc -w <<<"$targets")
total_s=$(awk -v h="$hours" 'BEGIN { printf "%d", h * 3600 }')
per_target=$(( total_s / n ))
round=$(( per_target < 1200 ? per_target : 1200 ))
rounds=$(( (per_target + round - 1) / round ))
root=$PWD/build-fuzz/campaign
mkdir -p "$root"
echo "fuzz-campaign: $hours h over $n targets: $rounds round(s) of $round s each; corpora in $root"
log=$root/campaign-$(date +%Y%m%dT%H%M%S).log
status=0
for r in $(seq 1 "$rounds"); do
  echo "=== round $r of $rounds" | tee -a "$log"
  KIN_FUZZ_CORPUS_ROOT=$root KIN_FUZZ_TARGETS="$targets" bash scripts/fuzz.sh "$round" \
    2>&1 | tee -a "$log" || status=1
done
echo "=== executions per target, all rounds:" | tee -a "$log"
grep -E '^fuzz: fuzz_[a-z_]+ ok' "$log" | awk '{ e[$2] += $4 } END { for (t in e) printf "  %s %d\n", t, e[t] }' | sort | tee -a "$log"
exit $status
