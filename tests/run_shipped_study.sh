#!/bin/sh
# The shipped study studies/lambda_sweep.yaml (docs/studies.md), shortened to 0.5 s runs: every
# run is a row of results.csv and every run is ok. Arguments: the psmc CLI, the output directory.
set -e
cli=$1
dir=$2
rm -rf "$dir"
"$cli" sweep studies/lambda_sweep.yaml --out "$dir" --set duration=0.5 -j 2
rows=$(wc -l < "$dir/results.csv")
ok=$(grep -c '^[0-9]*,[0-9]*,[0-9]*,ok,' "$dir/results.csv")
echo "results.csv: $rows lines, $ok runs ok"
test "$rows" -eq 11
test "$ok" -eq 10
