#!/usr/bin/env python3
"""Every relative link in the repository's Markdown resolves to a file, and every
`#anchor` to a heading of its target (GitHub's anchor rule, as build-fmu renders it) or to
an explicit `<a id="...">` in it.

    python3 tools/check_links.py [FILE.md ...]   (default: every tracked *.md)

Prints each broken link as `file:line: target (reason)` and exits 1 if there is one.
External links (http, https, mailto) are not fetched.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^\s*```")


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, spaces to '-', other punctuation dropped."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    return "".join("-" if c == " " else c.lower() for c in text if c.isalnum() or c in " -_")


def anchors(path: Path) -> set[str]:
    """The anchors of every heading in `path`, with GitHub's -1, -2 suffixes for repeats,
    and every explicit `<a id="...">`."""
    seen: dict[str, int] = {}
    out = set()
    fenced = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        out.update(re.findall(r'<a id="([^"]+)"', line))
        m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        base = anchor(m.group(2))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def broken_links(md: Path) -> list[str]:
    problems = []
    fenced = False
    for number, line in enumerate(md.read_text(encoding="utf-8").splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        for target in LINK.findall(re.sub(r"`[^`]*`", "", line)):
            if re.match(r"^[a-z]+:", target):
                continue
            file_part, _, frag = target.partition("#")
            dest = (md.parent / file_part).resolve() if file_part else md
            where = f"{md.relative_to(ROOT)}:{number}: {target}"
            if not dest.exists():
                problems.append(f"{where} (no such file)")
            elif frag and dest.suffix == ".md" and frag not in anchors(dest):
                problems.append(f"{where} (no heading with anchor #{frag})")
    return problems


def tracked_markdown() -> list[Path]:
    """Every Markdown file git tracks in the repository."""
    listed = subprocess.run(["git", "ls-files", "*.md"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.split()
    return [ROOT / f for f in listed]


def main(argv: list[str]) -> int:
    files = [Path(a).resolve() for a in argv] if argv else tracked_markdown()
    problems = [p for f in files for p in broken_links(f)]
    print("\n".join(problems) if problems else f"{len(files)} Markdown files: every link resolves")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
