#!/bin/sh
# The include check can fail: tools/check_includes.py on this fixture (a core header of model/
# including sim, MuJoCo and dynamics/, a public sim header including Boost, an io source
# including sim and CLI11, a sim source including analysis, an analysis source including
# experiments; and src/sim/ok.cpp, which follows the rules) must exit 1 and name exactly the lines of expected.txt.
# Usage: check.sh PYTHON SCRIPT
here=$(cd "$(dirname "$0")" && pwd)
out=$("$1" "$2" "$here"); rc=$?
printf '%s\n' "$out"
if [ "$rc" -ne 1 ]; then echo "include_rules_fixture: exit $rc, expected 1"; exit 1; fi
if ! printf '%s\n' "$out" | diff "$here/expected.txt" -; then
  echo "include_rules_fixture: the violations differ from expected.txt"; exit 1
fi
echo "include_rules_fixture: the check fails as it should"
