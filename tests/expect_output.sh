#!/bin/sh
# Runs a command and checks its exit status and its output (stdout and stderr together), both: CTest's
# PASS_REGULAR_EXPRESSION alone ignores the status, so a command printing the right text but exiting
# wrongly (or crashing after it) would pass.
#
# usage: expect_output.sh STATUS PATTERN... -- COMMAND [ARG...]
#   STATUS   the exit status the command must have (strata's errors exit 1; a crash is 128 + the signal)
#   PATTERN  an extended regular expression (grep -E) that some line must match, each on a line after the
#            one the pattern before it matched; !PATTERN: no line may match it
status=$1
shift
n=0
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  n=$((n + 1))
  eval "pattern_$n=\$1"
  shift
done
if [ "$1" != "--" ] || [ $# -lt 2 ]; then
  echo "usage: expect_output.sh STATUS PATTERN... -- COMMAND [ARG...]" >&2
  exit 2
fi
shift
out=$(mktemp) || exit 2
trap 'rm -f "$out"' EXIT
"$@" > "$out" 2>&1
got=$?
cat "$out"
fail=0
if [ "$got" -ne "$status" ]; then
  echo "expect_output.sh: exit status $got, expected $status" >&2
  fail=1
fi
line=0
i=1
while [ $i -le $n ]; do
  eval "pattern=\$pattern_$i"
  case $pattern in
    !*)
      if grep -q -E -e "${pattern#!}" "$out"; then
        echo "expect_output.sh: a line matches '${pattern#!}', which none may" >&2
        fail=1
      fi
      ;;
    *)
      hit=$(tail -n +$((line + 1)) "$out" | grep -n -E -m 1 -e "$pattern" | cut -d: -f1)
      if [ -z "$hit" ]; then
        echo "expect_output.sh: no line matches '$pattern' after line $line" >&2
        fail=1
      else
        line=$((line + hit))
      fi
      ;;
  esac
  i=$((i + 1))
done
exit $fail
