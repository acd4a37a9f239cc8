"""The repository is self-contained: no tracked file, and no file inside the packaged FMUs,
refers to a document outside the repository, and every "design §n.m" citation names a
section that docs/design.md has.

The forbidden strings are assembled at run time so that this file does not contain them."""
from __future__ import annotations

import re
import subprocess
import sys
import zipfile

import pytest

from conftest import ROOT, fmu_path

OLD = "SP" + "EC"
FORBIDDEN = [
    re.compile(rf"\b{OLD}\b"),                       # the old external design reference
    re.compile(re.escape("../" + "shared")),          # its directory beside the checkout
    re.compile(re.escape("shared/" + OLD)),
    re.compile(re.escape("/work/" + "shared")),
    re.compile(re.escape("000_" + "7a2988bed8449f37")),  # the paper's text file
]
# "design §6", "design §7.2/7.3", "design §4-5", "docs/design.md (5.2)"
CITE = re.compile(r"design §(\d+(?:\.\d+)?)((?:\s*[-/]\s*\d+(?:\.\d+)?)*)"
                  r"|docs/design\.md \((\d+(?:\.\d+)?)\)")
MORE = re.compile(r"\d+(?:\.\d+)?")


def tracked_texts():
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True,
                         capture_output=True).stdout.decode()
    for rel in filter(None, out.split("\0")):
        p = ROOT / rel
        if not p.is_file():
            continue
        try:
            yield rel, p.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue


def external_refs(name: str, text: str) -> list:
    return [f"{name}:{i}: {line.strip()}" for i, line in enumerate(text.splitlines(), 1)
            if any(f.search(line) for f in FORBIDDEN)]


def design_sections() -> set:
    heads = set()
    for line in (ROOT / "docs" / "design.md").read_text(encoding="utf-8").splitlines():
        m = re.match(r"^#{2,4}\s+(\d+(?:\.\d+)*)\.?\s", line)
        if m:
            heads.add(m.group(1))
    return heads


def dangling_citations(name: str, text: str, heads: set) -> list:
    bad = []
    for i, line in enumerate(text.splitlines(), 1):
        for m in CITE.finditer(line):
            nums = [m.group(1) or m.group(3)] + MORE.findall(m.group(2) or "")
            bad += [f"{name}:{i}: §{n} ({line.strip()})" for n in nums if n not in heads]
    return bad


def test_detectors_find_what_they_look_for():
    heads = design_sections()
    assert {"1.4", "4.4", "5.3", "6", "7.2", "10"} <= heads
    assert external_refs("x", f"see {OLD} 7.2 for it\nok line")
    assert external_refs("x", "see ../" + "shared/" + OLD + ".md")
    assert not external_refs("x", "spec = json.load(f)  # SPECIAL, SPECS, inspect")
    d = "design " + "§"  # split so that the real check does not see these examples
    line = f"{d}7.9 and {d}3-42"
    assert dangling_citations("x", line, heads) == [f"x:1: §7.9 ({line})", f"x:1: §42 ({line})"]
    assert not dangling_citations("x", f"{d}7.2/7.3, docs/design.md (5.3)", heads)


def test_no_tracked_file_refers_outside_the_repository():
    bad = [b for name, text in tracked_texts() for b in external_refs(name, text)]
    assert not bad, "references to files outside the repository:\n" + "\n".join(bad)


def test_every_design_citation_names_an_existing_section():
    heads = design_sections()
    bad = [b for name, text in tracked_texts() for b in dangling_citations(name, text, heads)]
    assert not bad, "citations of sections docs/design.md does not have:\n" + "\n".join(bad)


def test_mapping_script_has_nothing_left_to_do():
    r = subprocess.run([sys.executable, str(ROOT / "python/tools/cite_design.py"), "--check"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("name", ["DrillStringPlant", "DrillStringController"])
def test_fmu_contents_are_self_contained(name):
    with zipfile.ZipFile(fmu_path(name)) as z:
        names = z.namelist()
        assert "documentation/design.md" in names
        assert z.read("documentation/design.md") == (ROOT / "docs/design.md").read_bytes()
        heads = design_sections()
        for n in names:
            if n.endswith((".xml", ".html", ".md")):
                text = z.read(n).decode("utf-8")
                assert not external_refs(n, text), external_refs(n, text)
                assert not dangling_citations(n, text, heads)
        assert "design §" in z.read("documentation/index.html").decode("utf-8")


def test_mapping_script_rewrites_every_citation_form_once():
    import importlib.util

    spec = importlib.util.spec_from_file_location("cite_design",
                                                  ROOT / "python/tools/cite_design.py")
    cd = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cd)
    d = "design " + "§"
    cases = {
        f"({OLD} 7.2)": f"({d}7.2)",
        f"{OLD} 9.": f"{d}9.",
        f"{OLD} 6's bound": f"{d}6's bound",
        f"{OLD} sections 2-7.": f"{d}2-7.",
        f"{OLD} section 1.": f"{d}1.",
        f"{OLD} 7.2/7.3 and {OLD} 4-5": f"{d}7.2/7.3 and {d}4-5",
        f"{OLD} 1.1, 2": f"{d}1.1, 2",
    }
    for old, new in cases.items():
        assert cd.rewrite(old, "x") == new
        assert cd.rewrite(new, "x") == new  # idempotent
    with pytest.raises(SystemExit, match="section 12"):
        cd.rewrite(f"{OLD} 12", "x")
