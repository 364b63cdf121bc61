#!/usr/bin/env python3
"""Compare two output folders of `psmc paper` (or `psmc run`) byte for byte.

Usage: /usr/bin/python3 scripts/compare_outputs.py [--common-columns] DIR_A DIR_B

Every .csv, .json and .md file under DIR_A must exist under DIR_B with the same bytes, except
for the wall-clock times, which are masked: "wall_time_s" values in JSON; in reports, a line
naming a wall or total time and the rest of its table or paragraph. Figures are not compared
(their files embed dates). Exits 0 when identical, 1 with the differing files listed otherwise.
Used to check that a refactoring keeps the results (docs/layout.md).

--common-columns compares CSV files on the columns both have (by header name), value text for
value text, and lists the columns only one side has: for a change that adds log columns and must
leave every other value as it was. JSON and Markdown are then not compared.
"""
import pathlib
import re
import sys

WALL_JSON = re.compile(rb'("wall_time_s"\s*:\s*)[-+0-9.eE]+')


def masked(path: pathlib.Path) -> bytes:
    data = path.read_bytes()
    if path.suffix == ".json":
        return WALL_JSON.sub(rb"\1<wall>", data)
    if path.suffix == ".md":
        # a line naming a wall or total time masks itself and the rest of its paragraph or table
        out, in_wall = [], False
        for line in data.split(b"\n"):
            in_wall = (in_wall and line.strip() != b"") or b"wall" in line.lower() or b" total " in line.lower()
            out.append(b"<wall>" if in_wall else line)
        return b"\n".join(out)
    return data


def common_columns(p: pathlib.Path, q: pathlib.Path):
    """(equal on the shared columns, the columns only in p or only in q)."""
    ra = p.read_text().splitlines()
    rb = q.read_text().splitlines()
    ha, hb = ra[0].split(","), rb[0].split(",")
    shared = [c for c in ha if c in hb]
    ia, ib = [ha.index(c) for c in shared], [hb.index(c) for c in shared]
    same = len(ra) == len(rb) and all(
        [x.split(",")[i] for i in ia] == [y.split(",")[j] for j in ib] for x, y in zip(ra[1:], rb[1:]))
    return same, sorted(set(ha) ^ set(hb))


def main() -> int:
    args = sys.argv[1:]
    by_column = "--common-columns" in args
    args = [x for x in args if x != "--common-columns"]
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    a, b = pathlib.Path(args[0]), pathlib.Path(args[1])
    kinds = (".csv",) if by_column else (".csv", ".json", ".md")
    files = sorted(p for p in a.rglob("*") if p.suffix in kinds and p.is_file())
    if not files:
        print(f"{a}: no .csv, .json or .md files", file=sys.stderr)
        return 2
    differ = []
    unshared = set()
    for p in files:
        q = b / p.relative_to(a)
        if not q.is_file():
            differ.append(f"{p.relative_to(a)}: missing in {b}")
        elif by_column:
            same, only = common_columns(p, q)
            if not same:
                differ.append(f"{p.relative_to(a)}: differs on the shared columns")
            elif only:
                unshared.update(only)
        elif masked(p) != masked(q):
            differ.append(f"{p.relative_to(a)}: differs")
    extra = sorted(str(q.relative_to(b)) for q in b.rglob("*")
                   if q.suffix in kinds and q.is_file() and not (a / q.relative_to(b)).exists())
    differ += [f"{e}: only in {b}" for e in extra]
    counts = {s: sum(1 for p in files if p.suffix == s) for s in (".csv", ".json", ".md")}
    if differ:
        print("\n".join(differ))
        print(f"{len(differ)} of {len(files)} files differ")
        return 1
    if by_column:
        print(f"identical on the shared columns: {counts['.csv']} CSV files; columns on one side only: "
              + (", ".join(sorted(unshared)) or "none"))
        return 0
    print(f"identical: {counts['.csv']} CSV, {counts['.json']} JSON, {counts['.md']} Markdown files "
          "(wall-clock times masked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
