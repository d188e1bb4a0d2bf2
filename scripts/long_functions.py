#!/usr/bin/env python3
"""Functions longer than a limit in the C++ sources outside tests (a function here: a definition starting at
column 0 and ending at the next line that is only "}" at column 0, as .clang-format lays them out).

  long_functions.py [--limit N] [--root DIR]              list them, longest first
  long_functions.py --check FILE [--limit N] [--root DIR] fail (exit 1) if a function over the limit is not in FILE,
                                                           or is longer than FILE says (a ratchet: lines only go down)
FILE: lines "<lines> <path>:<function>" as the listing prints them."""
import argparse
import pathlib
import re
import subprocess
import sys

SKIP = re.compile(r"^(namespace|struct|class|enum|union|template|#|//|/\*|\}|extern|using|typedef|static_assert)")
NAME = re.compile(r"([A-Za-z_][\w:~<>]*)\s*\(")


def functions(path, text):
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line or line[0] in " \t" or SKIP.match(line):
            i += 1
            continue
        # A signature may span lines; it ends at a line ending in "{" before any ";".
        j = i
        sig = line
        while j < len(lines) and not lines[j].rstrip().endswith("{") and ";" not in lines[j]:
            j += 1
            if j < len(lines):
                sig += " " + lines[j].strip()
        if j >= len(lines) or ";" in lines[j] or "(" not in sig or sig.rstrip().endswith("= {"):
            i += 1
            continue
        k = j + 1
        while k < len(lines) and lines[k] != "}":
            if lines[k] and lines[k][0] not in " \t}#/" and not lines[k].startswith(")"):
                break  # another top-level line before the close: not a function body we can measure
            k += 1
        if k < len(lines) and lines[k] == "}":
            m = NAME.search(sig.split("(")[0] + "(")
            name = m.group(1) if m else sig[:40]
            yield name, k - i + 1
            i = k + 1
        else:
            i += 1


def scan(root):
    files = subprocess.run(["git", "ls-files", "*.cpp", "*.hpp"], cwd=root, capture_output=True, text=True,
                           check=True).stdout.split()
    out = []
    for f in files:
        if f.startswith("tests/"):
            continue
        text = (pathlib.Path(root) / f).read_text(errors="replace")
        for name, n in functions(f, text):
            out.append((n, f"{f}:{name}"))
    return sorted(out, reverse=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--limit", type=int, default=80)
    ap.add_argument("--root", default=str(pathlib.Path(__file__).resolve().parent.parent))
    ap.add_argument("--check")
    a = ap.parse_args()
    long = [(n, key) for n, key in scan(a.root) if n > a.limit]
    if not a.check:
        for n, key in long:
            print(n, key)
        return 0
    allowed = {}
    for line in pathlib.Path(a.check).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            n, key = line.split(None, 1)
            allowed[key] = int(n)
    bad = [(n, key) for n, key in long if key not in allowed or n > allowed[key]]
    for n, key in bad:
        was = allowed.get(key)
        print(f"{key}: {n} lines (limit {a.limit}" + (f", was {was})" if was else "; not in the list)"))
    gone = [key for key in allowed if key not in {k for _, k in long}]
    for key in gone:
        print(f"note: {key} is no longer over {a.limit} lines: remove it from {a.check}")
    if bad:
        print(f"{len(bad)} function(s) over {a.limit} lines: split them (docs/contributing.md, Function length)")
        return 1
    print(f"{len(long)} function(s) over {a.limit} lines, none new or longer than {a.check} allows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
