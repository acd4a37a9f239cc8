"""The README's fmpy example really runs, and what it prints is physical: after 60 s of
drilling at 60 rpm with WoB ramped to 15 t over 40 s the bit turns near 60 rpm and the string carries
the bit's Coulomb torque (0.5 * 15 t * g * 0.108 m = 7946 N.m) within 20 %."""
import re
import subprocess
import sys

from conftest import ROOT


def test_readme_example_runs():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "README has no python example"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 25
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    m = re.search(r"bit speed ([\d.]+) rad/s, string torque ([-\d]+) N.m", r.stdout)
    assert m, r.stdout
    omega_2, torque = float(m.group(1)), float(m.group(2))
    assert abs(omega_2 - 6.283) < 0.1
    assert abs(torque / 7946.0 - 1.0) < 0.05
