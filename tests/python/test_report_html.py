"""out/report.html as a reader gets it: `drillsim.demo` (S1 and S2, the figures of the two
layouts: one column per mode, and a mode x speed grid) writes the page, a real headless
browser (Debian's chromium, installed by `make test`) loads it and takes a screenshot, and
every figure is checked to be decoded and visibly painted in that screenshot.

The page itself carries no script: the browser's measurements come from a copy of the page
with a probe script appended, whose layout is the same (the probe's output comes last)."""
from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from conftest import ROOT, fmu_path

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars"]
WIDTH = 1400
PROBE = """<pre id="probe">pending</pre><script>
window.addEventListener("load", function () {
  var r = [];
  document.querySelectorAll("img").forEach(function (i) {
    var b = i.getBoundingClientRect();
    r.push({w: i.naturalWidth, h: i.naturalHeight, complete: i.complete,
            x: b.left + window.scrollX, y: b.top + window.scrollY,
            cw: b.width, ch: b.height});
  });
  document.getElementById("probe").textContent =
    JSON.stringify({imgs: r, height: document.documentElement.scrollHeight});
});
</script>"""


def chromium() -> str:
    exe = shutil.which("chromium")
    if exe is None:
        pytest.fail("chromium missing: `make test` installs it (apt-get install -y chromium)")
    return exe


def browser(args, timeout=180) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        return subprocess.run([chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                               *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    fmu_path("DrillStringPlant")
    fmu_path("DrillStringController")
    out = tmp_path_factory.mktemp("report")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "python")}
    r = subprocess.run([sys.executable, "-m", "drillsim.demo", "--out", str(out), "--only",
                        "S1", "S2", "--no-envelope", "--no-comm-check"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_page_is_self_contained(report):
    page = (report / "report.html").read_text(encoding="utf-8")
    md = (report / "report.md").read_text(encoding="utf-8")
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert figures == ["S1.png", "S2.png"]
    srcs = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert len(srcs) == len(figures)
    for src, f in zip(srcs, figures):
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == (report / f).read_bytes()
    # nothing the page would fetch: no script, no style sheet or image by reference
    assert "<script" not in page
    assert not re.search(r'(src|href)="(?!data:|#)', page)
    assert page.count("<table>") == 2
    sys.path.insert(0, str(ROOT / "python"))
    from drillsim import scenarios as S
    import html as h
    for sid in ("S1", "S2"):
        sc = S.load(sid)
        assert h.escape(sc["description"]) in page
        for c in S.cases(sc):
            assert f"<td>{h.escape(c['label'])}</td>" in page


def test_figures_are_grids_a_person_can_read(report):
    """S2 (3 modes x 3 speeds) is a grid with a speed and a torque row per mode, not a strip."""
    from drillsim.figures import case_grid
    from drillsim import scenarios as S
    labels = [c["label"] for c in S.cases(S.load("S2"))]
    assert case_grid(labels) == (["mode 4", "mode 1", "mode 5"],
                                 ["40 rpm", "60 rpm", "80 rpm"])
    assert case_grid(labels[:3]) is None
    w, h = Image.open(report / "S2.png").size
    assert w <= 1600 and h >= 0.8 * w, (w, h)
    w1, h1 = Image.open(report / "S1.png").size
    assert w1 <= 1600, (w1, h1)


def test_browser_renders_every_figure(report, tmp_path):
    page = (report / "report.html").read_text(encoding="utf-8")
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    r = browser([f"--window-size={WIDTH},1000", "--dump-dom", probe.as_uri()])
    assert r.returncode == 0, r.stderr[-2000:]
    m = re.search(r'<pre id="probe">([^<]*)</pre>', r.stdout)
    assert m and m.group(1) != "pending", r.stdout[-2000:]
    got = json.loads(m.group(1))
    imgs = got["imgs"]
    sizes = [Image.open(report / f).size for f in ("S1.png", "S2.png")]
    assert [(i["w"], i["h"]) for i in imgs] == sizes  # decoded at their full size
    assert all(i["complete"] and i["cw"] > 400 and i["ch"] > 200 for i in imgs)

    # screenshot of the page itself, tall enough for all of it
    height = int(min(got["height"], 12000))
    shot = tmp_path / "shot.png"
    r = browser([f"--window-size={WIDTH},{height}", f"--screenshot={shot}",
                 (report / "report.html").as_uri()])
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    im = np.asarray(Image.open(io.BytesIO(shot.read_bytes())).convert("RGB")).astype(int)
    assert im.shape[:2] == (height, WIDTH)
    for i in imgs:
        x0, y0 = int(i["x"]) + 2, int(i["y"]) + 2
        x1, y1 = int(i["x"] + i["cw"]) - 2, int(i["y"] + i["ch"]) - 2
        assert y1 <= height
        region = im[y0:y1, x0:x1]
        ink = (region.min(axis=2) < 200).mean()         # axes, text, curves
        colour = (np.abs(region[..., 0] - region[..., 2]) > 80).mean()  # red/blue curves
        assert 0.01 < ink < 0.5, ink
        assert colour > 0.002, colour
        # painted where the figure is: every quarter of the figure has ink
        hq, wq = region.shape[0] // 2, region.shape[1] // 2
        for q in (region[:hq, :wq], region[:hq, wq:], region[hq:, :wq], region[hq:, wq:]):
            assert (q.min(axis=2) < 200).mean() > 0.005
    # and outside the figures the page is text on white (a blank strip between them)
    gap = im[int(imgs[0]["y"] + imgs[0]["ch"]) + 5:int(imgs[1]["y"]) - 5]
    assert gap.size and (gap.min(axis=2) < 200).mean() < 0.2
