#!/usr/bin/env python3
"""Checks that a report folder links every figure: every PNG under DIR is the target of a relative markdown link
or image in DIR/report.md with a caption (link text that is not empty and not just the file name), every PNG link
points at a file that exists, and report.md has a "## Figures" index before its other sections that lists every
figure. Independent of mocart-eval's own indexer (reporting/src/report_figures.cpp). Exit 0 if so, 1 with one line
per problem otherwise.

    scripts/check_report_figures.py DIR
"""
import os
import re
import sys

LINK = re.compile(r"!?\[([^\]]*)\]\(([^)\s]+\.png)(?:\s+\"[^\"]*\")?\)", re.IGNORECASE)


def check(folder):
    problems = []
    md_path = os.path.join(folder, "report.md")
    try:
        with open(md_path, encoding="utf-8") as f:
            md = f.read()
    except OSError as e:
        return [f"{md_path}: cannot read: {e}"]
    pngs = set()
    for root, _, files in os.walk(folder):
        for name in files:
            if name.lower().endswith(".png"):
                pngs.add(os.path.relpath(os.path.join(root, name), folder).replace(os.sep, "/"))
    links = {}
    for caption, target in LINK.findall(md):
        target = target[2:] if target.startswith("./") else target
        links.setdefault(target, []).append(caption.strip())
    for png in sorted(pngs):
        if png not in links:
            problems.append(f"{md_path}: {png} is not linked")
        elif not any(c and c not in (png, os.path.basename(png)) for c in links[png]):
            problems.append(f"{md_path}: {png} is linked without a caption ({links[png]})")
    for target in sorted(links):
        if target.startswith("/") or "://" in target:
            problems.append(f"{md_path}: {target} is not a relative link")
        elif not os.path.isfile(os.path.join(folder, target)):
            problems.append(f"{md_path}: links {target}, which does not exist")
    headings = [m.group(0) for m in re.finditer(r"^## .*$", md, re.MULTILINE)]
    if not headings or headings[0] != "## Figures":
        problems.append(f"{md_path}: the first section is {headings[0] if headings else 'missing'!r}, "
                        "not the '## Figures' index")
    else:
        start = md.index("\n## Figures") if "\n## Figures" in md else md.index("## Figures")
        rest = md[start + 1:]
        nxt = rest.find("\n## ")
        index = rest if nxt < 0 else rest[:nxt]
        listed = {t[2:] if t.startswith("./") else t for _, t in LINK.findall(index)}
        for png in sorted(pngs - listed):
            problems.append(f"{md_path}: {png} is not in the Figures index")
    return problems


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    problems = check(argv[1])
    for p in problems:
        print(p)
    if not problems:
        print(f"{argv[1]}/report.md links every figure")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
