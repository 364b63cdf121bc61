# A reference read from a table (csv_reference.csv: t, then one column per joint), linearly
# interpolated; q̇_d is the slope of the segment. Also shows a piecewise-constant event.
name: csv_reference
description: reference trajectory from a CSV file
controller: {kind: psmc, lambda: 0.2}
reference: {csv: csv_reference.csv}
duration: 4.0
event: {time: 0.5}
