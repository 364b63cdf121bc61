#!/usr/bin/env python3
"""Compare two output folders of `psmc paper` (or `psmc run`) byte for byte.

Usage: /usr/bin/python3 scripts/compare_outputs.py DIR_A DIR_B

Every .csv, .json and .md file under DIR_A must exist under DIR_B with the same bytes, except
for the wall-clock times, which are masked: "wall_time_s" values in JSON; in reports, a line
naming a wall or total time and the rest of its table or paragraph. Figures are not compared
(their files embed dates). Exits 0 when identical, 1 with the differing files listed otherwise.
Used to check that a refactoring keeps the results (docs/layout.md).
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


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    a, b = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    files = sorted(p for p in a.rglob("*") if p.suffix in (".csv", ".json", ".md") and p.is_file())
    if not files:
        print(f"{a}: no .csv, .json or .md files", file=sys.stderr)
        return 2
    differ = []
    for p in files:
        q = b / p.relative_to(a)
        if not q.is_file():
            differ.append(f"{p.relative_to(a)}: missing in {b}")
        elif masked(p) != masked(q):
            differ.append(f"{p.relative_to(a)}: differs")
    extra = sorted(str(q.relative_to(b)) for q in b.rglob("*")
                   if q.suffix in (".csv", ".json", ".md") and q.is_file() and not (a / q.relative_to(b)).exists())
    differ += [f"{e}: only in {b}" for e in extra]
    counts = {s: sum(1 for p in files if p.suffix == s) for s in (".csv", ".json", ".md")}
    if differ:
        print("\n".join(differ))
        print(f"{len(differ)} of {len(files)} files differ")
        return 1
    print(f"identical: {counts['.csv']} CSV, {counts['.json']} JSON, {counts['.md']} Markdown files "
          "(wall-clock times masked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
