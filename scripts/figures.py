#!/usr/bin/env python3
"""The figures in README.md and docs/*.md that come from a run, written from that run's output, not typed.

A generated block in a markdown file:

    <!-- figures: eval.txt paragraphs="^metric |^beyond the paper" -->
    ```
    (replaced by the command)
    ```
    <!-- /figures -->

names a file of the main job's report folder (report/ of `bash scripts/run_demo.sh`) and, optionally, which of its
paragraphs (blocks of lines between blank lines) to take: those whose first line matches the regex. Without
`paragraphs`, the whole file. The block's content is that text in a code fence; with `markdown` after the spec (a
source that is Markdown itself: a report section's table), the text as it is. `lines="REGEX"` keeps only the lines
of what was picked that match it (a few rows of a long section).

  figures.py --report DIR [--write] FILE...   check (exit 1 naming each stale block) or rewrite the blocks
A block whose source is missing from DIR is reported and counts as stale."""
import argparse
import pathlib
import re
import sys

BLOCK = re.compile(r"(<!-- figures: (?P<spec>[^>]*?) -->\n)(?P<body>.*?)(<!-- /figures -->)", re.S)
SPEC = re.compile(r'^(?P<src>\S+)(?:\s+paragraphs="(?P<par>[^"]*)")?(?:\s+lines="(?P<lines>[^"]*)")?'
                  r'(?P<md>\s+markdown)?\s*$')


def generated(report: pathlib.Path, spec: str):
    m = SPEC.match(spec)
    if not m:
        return None, f"cannot read the block's spec '{spec}'"
    path = report / m.group("src")
    if not path.is_file():
        return None, f"{path} is missing (run bash scripts/run_demo.sh first)"
    text = path.read_text()
    if m.group("par"):
        want = re.compile(m.group("par"))
        paragraphs = [p.strip("\n") for p in re.split(r"\n\s*\n", text)]
        picked = [p for p in paragraphs if p and want.search(p.split("\n", 1)[0])]
        if not picked:
            return None, f"{path}: no paragraph starts with a line matching '{m.group('par')}'"
        text = "\n\n".join(picked)
    if m.group("lines"):
        keep = re.compile(m.group("lines"))
        text = "\n".join(line for line in text.split("\n") if keep.search(line))
        if not text:
            return None, f"{path}: no line matches '{m.group('lines')}'"
    text = "\n".join(line.rstrip() for line in text.strip("\n").split("\n"))  # no trailing blanks in markdown
    return (text + "\n", None) if m.group("md") else ("```\n" + text + "\n```\n", None)


def process(md: pathlib.Path, report: pathlib.Path, write: bool):
    text = md.read_text()
    stale, problems, n = [], [], 0

    def repl(m):
        nonlocal n
        n += 1
        body, err = generated(report, m.group("spec"))
        if err:
            problems.append(f"{md}: block '{m.group('spec')}': {err}")
            return m.group(0)
        if body != m.group("body"):
            stale.append(f"{md}: block '{m.group('spec')}' differs from {report}")
        return m.group(1) + body + m.group(4)

    new = BLOCK.sub(repl, text)
    if write and new != text:
        md.write_text(new)
    return n, stale, problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--report", required=True, help="the main job's report folder")
    ap.add_argument("--write", action="store_true", help="rewrite the blocks (default: check them)")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    report = pathlib.Path(a.report)
    total, bad = 0, 0
    for f in a.files:
        n, stale, problems = process(pathlib.Path(f), report, a.write)
        total += n
        for line in problems:
            print(line)
        bad += len(problems)
        if not a.write:
            for line in stale:
                print(line)
            bad += len(stale)
    verb = "rewritten from" if a.write else "checked against"
    print(f"figures: {total} generated block(s) {verb} {report}" + (f", {bad} stale or unreadable" if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
