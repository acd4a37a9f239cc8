"""out/report.html: the validation report as one self-contained page.

The page is rendered from the same Markdown lines `make demo` writes to out/report.md, so the
two never disagree. It needs nothing but the file itself: the figures are embedded as base64
`data:` URIs, the style sheet is inline, there is no script and no external link.

The Markdown subset the report uses: `#`..`####` headings, paragraphs, `- ` lists, pipe
tables (header row, separator row), a line that is only an image `![alt](file)`, and inline
`code`, **bold** and *emphasis*.
"""
from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from typing import Iterable, List

STYLE = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.3em; margin-top: 2em;
     border-bottom: 1px solid #ccc; } h3 { font-size: 1.1em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; }
th { background: #f2f2f2; } tr:nth-child(even) td { background: #fafafa; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto;
         border: 1px solid #eee; } figcaption { font-size: 0.85em; color: #555; }
code { background: #f4f4f4; padding: 0 3px; }
nav ul { columns: 2; }
"""

IMAGE = re.compile(r"^!\[([^\]]*)\]\(([^)]+)\)\s*$")
NUMBER = re.compile(r"^[-+>=<~ ]*[-+]?(\d[\d.,]*([eE][-+]?\d+)?|inf|-)( ?%)?$")


def inline(text: str) -> str:
    """Escapes `text` and renders `code`, **bold** and *emphasis*."""
    out = []
    for k, part in enumerate(re.split(r"(`[^`]*`)", text)):
        if k % 2:
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
            continue
        s = html.escape(part)
        s = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", s)
        s = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<em>\1</em>", s)
        out.append(s)
    return "".join(out)


def data_uri(path: Path) -> str:
    mime = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg"}.get(
        path.suffix.lower(), "application/octet-stream")
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _cells(line: str) -> List[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _table(lines: List[str]) -> str:
    head, body = _cells(lines[0]), [_cells(x) for x in lines[2:]]
    rows = ["<tr>" + "".join(f"<th>{inline(c)}</th>" for c in head) + "</tr>"]
    for r in body:
        rows.append("<tr>" + "".join(
            f'<td class="num">{inline(c)}</td>' if NUMBER.match(c) else f"<td>{inline(c)}</td>"
            for c in r) + "</tr>")
    return "<table>\n" + "\n".join(rows) + "\n</table>"


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def render(md_lines: Iterable[str], figure_dir: Path, title: str = "Validation report") -> str:
    """The page for the Markdown `md_lines`; images are read from `figure_dir` and embedded
    (a missing image file is an error, not a broken link)."""
    lines = "\n".join(md_lines).splitlines()
    body: List[str] = []
    toc: List[str] = []
    para: List[str] = []
    items: List[str] = []

    def flush() -> None:
        if para:
            body.append("<p>" + inline(" ".join(para)) + "</p>")
            para.clear()
        if items:
            body.append("<ul>\n" + "\n".join(f"<li>{inline(i)}</li>" for i in items)
                        + "\n</ul>")
            items.clear()

    i = 0
    while i < len(lines):
        line = lines[i]
        s = line.strip()
        m = re.match(r"^(#{1,4})\s+(.*)$", s)
        img = IMAGE.match(s)
        if not s:
            flush()
        elif m:
            flush()
            level, text = len(m.group(1)), m.group(2)
            anchor = _slug(text)
            body.append(f'<h{level} id="{anchor}">{inline(text)}</h{level}>')
            if level == 2:
                toc.append(f'<li><a href="#{anchor}">{inline(text)}</a></li>')
        elif img:
            flush()
            alt, src = img.group(1), img.group(2)
            body.append(f'<figure><img alt="{html.escape(alt)}" '
                        f'src="{data_uri(figure_dir / src)}">'
                        f"<figcaption>{html.escape(src)}</figcaption></figure>")
        elif s.startswith("|") and i + 1 < len(lines) and re.match(
                r"^\|(\s*:?-+:?\s*\|)+\s*$", lines[i + 1].strip()):
            flush()
            j = i + 2
            while j < len(lines) and lines[j].strip().startswith("|"):
                j += 1
            body.append(_table(lines[i:j]))
            i = j
            continue
        elif s.startswith("- "):
            if para:
                flush()
            items.append(s[2:])
        elif items and line.startswith("  "):
            items[-1] += " " + s
        else:
            if items:
                flush()
            para.append(s)
        i += 1
    flush()
    nav = ("<nav><ul>\n" + "\n".join(toc) + "\n</ul></nav>") if toc else ""
    h1 = next((k for k, b in enumerate(body) if b.startswith("<h1")), None)
    if h1 is not None and nav:
        body.insert(h1 + 1, nav)
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head>\n<body>\n" + "\n".join(body)
            + "\n</body></html>\n")
