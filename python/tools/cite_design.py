#!/usr/bin/env python3
"""Rewrites citations of the old external design reference into citations of docs/design.md.

The old reference was a file outside this repository, cited as "<TOKEN> n.m" (the token is
assembled below so that this file does not contain it). Every citation becomes
"design §n.m", with the section number mapped through SECTION_MAP; the sections the map points
to must exist as headings of docs/design.md. Idempotent: a second run changes nothing.

Usage (from anywhere inside the repository; Python standard library only):

    python3 python/tools/cite_design.py           # rewrite the tracked files in place
    python3 python/tools/cite_design.py --check   # exit 1 if a file would change

Run it again after merging branches that still carry old citations. A mention of the token
that is not a numbered citation (e.g. prose about the file) cannot be mapped mechanically: the
script lists it with its file and line and exits 1, to be rewritten by hand.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

TOKEN = "SP" + "EC"

# old section -> design.md section. The design document keeps the old numbering of the
# topics (plant 1, two-mass model 2, PI_m 3, tuning 4, estimator 5, back-spin 6,
# auto-tuning 7, interfaces 8, validation 9, robustness 10) and adds subsections of its own.
SECTION_MAP = {
    "1": "1", "1.1": "1.1", "1.2": "1.2", "1.3": "1.3", "1.4": "1.4", "1.5": "1.5",
    "1.6": "1.6",
    "2": "2",
    "3": "3",
    "4": "4",
    "5": "5",
    "6": "6",
    "7": "7", "7.1": "7.1", "7.2": "7.2", "7.3": "7.3",
    "8": "8",
    "9": "9",
    "10": "10",
}

NUM = r"\d+(?:\.\d+)?"
# "<TOKEN> 7.2", "<TOKEN> section 1", "<TOKEN> sections 2-7", "<TOKEN> 7.2/7.3", "<TOKEN> 4-5"
CITATION = re.compile(
    rf"\b{TOKEN}(?:\s+sections?)?\s+({NUM})((?:\s*[-/]\s*{NUM})*)(?![\d.]*\d)"
)
REST_NUM = re.compile(rf"(\s*[-/]\s*)({NUM})")
ANY = re.compile(rf"\b{TOKEN}\b")

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "docs" / "design.md"


def design_sections() -> set:
    """Section numbers that are headings of docs/design.md ("## 6. ..", "### 7.2 ..")."""
    out = set()
    for line in DESIGN.read_text(encoding="utf-8").splitlines():
        m = re.match(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", line)
        if m:
            out.add(m.group(1))
    return out


def map_section(n: str, where: str) -> str:
    if n not in SECTION_MAP:
        raise SystemExit(f"{where}: section {n} has no entry in SECTION_MAP")
    return SECTION_MAP[n]


def rewrite(text: str, where: str) -> str:
    def repl(m: re.Match) -> str:
        first = map_section(m.group(1), where)
        rest = REST_NUM.sub(lambda r: r.group(1) + map_section(r.group(2), where), m.group(2))
        return f"design §{first}{rest}"

    return CITATION.sub(repl, text)


def tracked_files() -> list:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                         capture_output=True).stdout
    return [ROOT / p for p in out.decode().split("\0") if p]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if needed")
    a = ap.parse_args(argv)
    have = design_sections()
    missing = sorted({v for v in SECTION_MAP.values() if v not in have})
    if missing:
        print(f"docs/design.md has no heading for section(s) {', '.join(missing)}",
              file=sys.stderr)
        return 1
    changed, leftovers = [], []
    for f in tracked_files():
        if not f.is_file():
            continue
        try:
            text = f.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        rel = f.relative_to(ROOT)
        new = rewrite(text, str(rel))
        if new != text:
            changed.append(rel)
            if not a.check:
                f.write_text(new, encoding="utf-8")
        for i, line in enumerate(new.splitlines(), 1):
            if ANY.search(line):
                leftovers.append(f"{rel}:{i}: {line.strip()}")
    for c in changed:
        print(("would rewrite " if a.check else "rewrote ") + str(c))
    for l in leftovers:
        print(f"not a numbered citation, rewrite by hand: {l}", file=sys.stderr)
    return 1 if leftovers or (a.check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
