#!/usr/bin/env python3
"""Check the relative links of the README, docs/ and python/README.md (stdlib only).

Every [text](target) that is not a URL must name an existing file, and a #anchor must be a
heading of that file (GitHub's anchor rule: lower case, punctuation dropped, spaces to -).
Usage: python3 scripts/check_doc_links.py   (exit 1 and a list if a link is broken)
"""
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchors(path):
    out, seen = set(), {}
    in_code = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            in_code = not in_code
        if in_code or not line.startswith("#"):
            continue
        text = line.lstrip("#").strip()
        text = re.sub(r"`|\*", "", text)
        a = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
        n = seen.get(a, 0)
        seen[a] = n + 1
        out.add(a if n == 0 else f"{a}-{n}")
    return out


def main():
    files = [ROOT / "README.md", ROOT / "python" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    bad = []
    for f in files:
        text = re.sub(r"```.*?```", "", f.read_text(encoding="utf-8"), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):
                continue
            name, _, anchor = target.partition("#")
            dest = (f.parent / name).resolve() if name else f
            if not dest.exists():
                bad.append(f"{f.relative_to(ROOT)}: {target}: no such file")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                bad.append(f"{f.relative_to(ROOT)}: {target}: no such heading")
    for b in bad:
        print(b)
    print(f"{len(files)} files, {'broken links: ' + str(len(bad)) if bad else 'all links resolve'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
