#!/usr/bin/env bash
# Instructions per round trip through palpate's layer vs the raw vendor API, counted by
# callgrind (repeatable, unlike wall-clock time on a shared machine).
#
# For each backend and path, runs the intra-process flat-out ping-pong with N1 and N2
# samples under callgrind and reports (I(N2) − I(N1)) / (N2 − N1): the marginal cost of one
# round trip (both directions, both ends), with start-up and discovery cancelled out.
#
#   components/dds/bench/instructions.sh [BENCH_BINARY] [N1] [N2]
set -euo pipefail
bench="${1:-$(dirname "$0")/../../../install/palpate/lib/palpate/palpate_latency_bench}"
n1="${2:-2000}"
n2="${3:-4000}"
command -v valgrind >/dev/null || { echo "valgrind is needed" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
count() {  # config samples → total instructions
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bench" --config "$1" --samples "$2" \
    --domain 92 >/dev/null 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }
  grep -m1 '^summary:' "$tmp/cg.out" | awk '{print $2}'
}
printf '%-10s %-8s %14s\n' backend path instr/round-trip
for backend in fastdds cyclonedds; do
  declare -A per
  for path in raw palpate; do
    a=$(count "$backend:$path:intra:flat" "$n1")
    b=$(count "$backend:$path:intra:flat" "$n2")
    per[$path]=$(( (b - a) / (n2 - n1) ))
    printf '%-10s %-8s %14d\n' "$backend" "$path" "${per[$path]}"
  done
  awk -v r="${per[raw]}" -v p="${per[palpate]}" -v b="$backend" \
    'BEGIN { printf "%-10s overhead %+.1f%%\n", b, 100 * (p - r) / r }'
done
