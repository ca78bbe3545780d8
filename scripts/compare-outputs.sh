#!/usr/bin/env bash
# Compares what two larson binaries print and record, for refactors that must
# change nothing: fig2's summary (text, and JSON less its wall times), a sweep's
# rows (sorted: rows land in the order runs finish), `larson events` and `larson inspect` on .rrd and .mcap recordings of
# fig2, and the .mcap bytes of a short recording (MCAP output is deterministic;
# .rrd files hold random chunk ids, so they are compared through read-back).
#   bash scripts/compare-outputs.sh OLD_BINARY NEW_BINARY
# Exits 1 if anything differs, and names what.
set -u
OLD=$(realpath "${1:?usage: compare-outputs.sh OLD_BINARY NEW_BINARY}")
NEW=$(realpath "${2:?usage: compare-outputs.sh OLD_BINARY NEW_BINARY}")
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
differ=0
timings() { sed -E 's/\([0-9.]+ s\)//; s/"([a-z_]+_)?secs": ?[0-9.e-]+,?//g' "$1" | grep -v '^ *$'; }
same() { # label, command producing a file for each binary (placeholder BIN, OUT)
  local label=$1 cmd=$2 filter=${3:-cat}
  for side in old new; do
    local bin=$OLD; [ $side = new ] && bin=$NEW
    mkdir -p "$W/$side"
    (cd "$W/$side" && eval "${cmd//BIN/$bin}" > "$W/$side/$label.out" 2>/dev/null)
  done
  if diff <($filter "$W/old/$label.out") <($filter "$W/new/$label.out") > "$W/$label.diff"; then
    echo "same: $label"
  else
    echo "DIFFERS: $label"; head -20 "$W/$label.diff"; differ=1
  fi
}
same fig2-summary "BIN run --scene fig2 --quiet" timings
same fig2-json "BIN run --scene fig2 --quiet --json" timings
same sweep-rows "BIN sweep --alpha 0.25,0.1 --beta 0.3 --seeds 2 --out s.csv --quiet --no-charts >/dev/null 2>&1 || BIN sweep --alpha 0.25,0.1 --beta 0.3 --seeds 2 --out s.csv --quiet --charts none >/dev/null 2>&1; sort s.csv"
same fig2-events-rrd "BIN run --scene fig2 --quiet --out f.rrd >/dev/null && BIN events f.rrd && rm f.rrd"
same fig2-events-mcap "BIN run --scene fig2 --quiet --out f.mcap >/dev/null && BIN events f.mcap && rm f.mcap"
same short-recordings "BIN run --scene fig2 --t-end 2.3 --log-every 50 --quiet --out s.rrd --out s.mcap >/dev/null && for t in 2.1 2.2 2.3; do BIN inspect s.rrd --at \$t --json; BIN inspect s.mcap --at \$t --json; done"
if cmp -s "$W/old/s.mcap" "$W/new/s.mcap"; then echo "same: short .mcap, byte for byte"; else echo "DIFFERS: short .mcap bytes"; differ=1; fi
exit $differ
