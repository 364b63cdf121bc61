#!/bin/sh
# A shipped study (docs/studies.md), its runs shortened: every run is a row of results.csv and
# every run is ok. Arguments: the psmc CLI, the study file, the output directory, the number of
# runs, the run duration [s].
set -e
cli=$1
study=$2
dir=$3
runs=$4
duration=$5
rm -rf "$dir"
"$cli" sweep "$study" --out "$dir" --set duration="$duration" -j 2
rows=$(wc -l < "$dir/results.csv")
ok=$(grep -c '^[0-9]*,[0-9]*,[0-9]*,ok,' "$dir/results.csv")
echo "results.csv: $rows lines, $ok runs ok"
test "$rows" -eq $((runs + 1))
test "$ok" -eq "$runs"
