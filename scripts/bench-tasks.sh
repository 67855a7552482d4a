#!/usr/bin/env bash
# Plans every example and task scene (examples/*.toml, examples/tasks/*.toml)
# with the release build, on 1 and 2 threads, in the optimal and the bounded
# (w = 1.5) search, and prints a Markdown table: contact states (elaborated of
# all), regrasps, nodes expanded, LP solves, wall seconds on 1 and 2 threads
# (median of RUNS runs each, default 3) and their ratio, and the process peak.
#
#   bash scripts/bench-tasks.sh [RUNS] [SCENE ...]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
shift || true
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  scenes=(examples/*.toml examples/tasks/*.toml)
fi
cargo build --release -p gm-cli --quiet
gm=target/release/gm
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# median of the numbers on stdin
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

echo "| scene | search | states | plan | expanded | LP solves | s, 1 thread | s, 2 threads | 1/2 | peak MiB |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for scene in "${scenes[@]}"; do
  name=$(basename "$scene" .toml)
  for search in optimal bounded; do
    args=()
    if [ "$search" = bounded ]; then
      args=(--set 'planner.search="bounded"' --set planner.suboptimality=1.5)
    fi
    for threads in 1 2; do
      : >"$tmp/t$threads"
      for _ in $(seq "$runs"); do
        /usr/bin/time -f "%e %M" -o "$tmp/time" "$gm" plan "$scene" --quiet --threads "$threads" \
          "${args[@]}" --out "$tmp/plan.json" >/dev/null 2>&1 || true
        read -r wall kib <"$tmp/time"
        echo "$wall" >>"$tmp/t$threads"
        echo "$kib" >>"$tmp/m$threads"
      done
    done
    t1=$(median <"$tmp/t1")
    t2=$(median <"$tmp/t2")
    peak=$(median <"$tmp/m2")
    row=$(python3 - "$tmp/plan.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
s = p["stats"]
cs = p.get("contact_states") or {}
states = cs.get("states") or []
elaborated = sum(1 for st in states if st.get("elaborated"))
st = f"{elaborated} of {len(states)}" if states else f"{len(s['states'])}"
if p["status"] == "found":
    plan = f"{p['summary']['regrasps']} regrasps, {p['summary']['steps']} steps"
else:
    plan = p["status"]
print(f"{st} | {plan} | {s['nodes_expanded']:,} | {s['lp_solves']:,}")
PY
)
    ratio=$(python3 -c "print(f'{$t1/$t2:.2f}' if $t2 > 0 else '-')")
    mib=$(python3 -c "print(f'{$peak/1024:.0f}')")
    echo "| $name | $search | $row | $t1 | $t2 | $ratio | $mib |"
    rm -f "$tmp/m1" "$tmp/m2"
  done
done
