#!/usr/bin/env bash
# One stage of `make test`, timed: run COMMAND, append "NAME<TAB>seconds<TAB>exit status" to
# LOG, and exit with the command's status; where it failed, print the stages so far first.
# --summary LOG prints every stage's time and the total (the end of `make test`).
#
# Usage: timed_stage.sh LOG NAME COMMAND [ARG ...]
#        timed_stage.sh --summary LOG
set -u
summary() {
  echo "== make test, wall time per stage"
  awk -F'\t' '{ printf "  %-32s %6d s  %s\n", $1, $2, ($3 == 0 ? "ok" : "FAILED (" $3 ")"); t += $2 }
              END { printf "  %-32s %6d s (%d min %d s)\n", "total", t, t / 60, t % 60 }' "$1"
}
if [ "${1:-}" = "--summary" ]; then
  summary "$2"
  exit 0
fi
log=$1 name=$2
shift 2
start=$(date +%s)
"$@"
rc=$?
printf '%s\t%d\t%d\n' "$name" "$(( $(date +%s) - start ))" "$rc" >> "$log"
[ "$rc" -eq 0 ] || summary "$log"
exit "$rc"
