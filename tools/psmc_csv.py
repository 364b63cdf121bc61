"""Reading the CSV logs psmc writes (shared by the plotting tools)."""
import csv


def read_csv(path):
    """Column name -> list of floats."""
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        cols = [[] for _ in header]
        for row in rows:
            for c, v in zip(cols, row):
                c.append(float(v))
    return dict(zip(header, cols))
