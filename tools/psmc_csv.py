"""Shared by the plotting tools: reading the CSV logs psmc writes, and writing a figure the way
psmc writes its own files (under a temporary name, renamed when complete)."""
import csv
import os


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


def save_figure(fig, path, **savefig_kwargs):
    """fig.savefig(path, ...) through the temporary .NAME.partial-PID in the same directory
    (psmc's io::temporary_path convention), fsync'ed and renamed to PATH only when complete: a
    failed or interrupted plot never leaves a truncated figure under PATH, and an earlier PATH
    stays as it was. The format comes from PATH's extension."""
    directory, name = os.path.split(path)
    tmp = os.path.join(directory, f".{name}.partial-{os.getpid()}")
    try:
        fig.savefig(tmp, format=os.path.splitext(name)[1][1:], **savefig_kwargs)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.remove(tmp)
        except FileNotFoundError:
            pass
        raise
