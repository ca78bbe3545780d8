#!/usr/bin/env bash
# `larson run --connect` streams to a real Rerun viewer's gRPC server: the
# stream the server receives (saved with `rerun --save`) reads back as the
# same recording as the run's own .rrd: the same steps, objects and events.
#   scripts/check_connect.sh RERUN LARSON
set -euo pipefail
RERUN=$1
LARSON=$2
DIR=$(mktemp -d)
PORT=9879
trap 'pkill -9 -f "rerun --port $PORT" 2>/dev/null || true; rm -rf "$DIR"' EXIT
"$RERUN" --port $PORT --save "$DIR/live.rrd" > "$DIR/server.log" 2>&1 &
SERVER=$!
# Out of the job table: its end is not reported as a shell job's.
disown $SERVER
for _ in $(seq 50); do
  (echo > /dev/tcp/127.0.0.1/$PORT) 2>/dev/null && break
  sleep 0.2
done
"$LARSON" run --scene fig2 --t-end 2.3 --log-every 10 --quiet \
  --connect rerun+http://127.0.0.1:$PORT/proxy --out "$DIR/file.rrd" > "$DIR/run.txt"
grep -q "streamed to the viewer at rerun+http://127.0.0.1:$PORT/proxy" "$DIR/run.txt"
sleep 2
# `rerun` may be a wrapper that runs the real binary as its child: stop both.
pkill -INT -P $SERVER 2>/dev/null || true
kill -INT $SERVER 2>/dev/null || true
for _ in $(seq 50); do
  kill -0 $SERVER 2>/dev/null || break
  sleep 0.2
done
kill -9 $SERVER 2>/dev/null || true
pkill -9 -f "rerun --port $PORT" 2>/dev/null || true
for what in "events" "inspect"; do
  "$LARSON" $what "$DIR/file.rrd" --json > "$DIR/file.$what.json"
  "$LARSON" $what "$DIR/live.rrd" --json > "$DIR/live.$what.json" 2> "$DIR/live.$what.err"
  # The file's own path may differ, and a stream the server saved up to its
  # stop has no footer (complete: false, and its problem says so); nothing
  # else may differ.
  if ! diff <(grep -v '"path"\|"complete"\|"problem"' "$DIR/file.$what.json") \
            <(grep -v '"path"\|"complete"\|"problem"' "$DIR/live.$what.json") > "$DIR/diff.txt"; then
    echo "check_connect: $what differs between the file and the streamed recording:" >&2
    head -20 "$DIR/diff.txt" >&2
    exit 1
  fi
done
steps=$(grep -c '"step"' "$DIR/file.events.json" || true)
echo "check_connect: the streamed recording reads back as the file ($steps events)"
