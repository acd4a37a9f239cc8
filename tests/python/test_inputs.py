"""Bad input files get a clear error, never a traceback: a malformed scenario or sweep file
names the file, line and column; an unknown key names the valid keys; an out-of-range value
names the variable and the range from the FMU's modelDescription."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from drillsim import scenarios as S
from drillsim import sweep as W
from drillsim.inputs import InputError
from drillsim.master import CONTROLLER_FMU, PLANT_FMU, ROOT

pytestmark = pytest.mark.usefixtures("plant_path", "controller_path")


def sweep_cli(path, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "python")}
    return subprocess.run([sys.executable, "-m", "drillsim.sweep", str(path), "--out",
                           str(tmp_path / "r.parquet"), "--workers", "0", "--no-progress"],
                          capture_output=True, text=True, env=env, timeout=120)


def ci_sweep() -> dict:
    return json.loads((ROOT / "sweeps" / "ci.json").read_text())


def test_malformed_sweep_names_file_line_and_column(tmp_path):
    p = tmp_path / "bad.json"
    text = json.dumps(ci_sweep(), indent=1).splitlines()
    text[4] += " @"  # a stray character at the end of line 5
    p.write_text("\n".join(text))
    r = sweep_cli(p, tmp_path)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert f"{p}:5:" in r.stderr and "malformed JSON" in r.stderr, r.stderr


def test_unknown_sweep_key_names_the_valid_keys(tmp_path):
    d = ci_sweep()
    d["base"]["rmp"] = 60
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d, indent=1))
    line = next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if '"rmp"' in ln)
    r = sweep_cli(p, tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "unknown keys ['rmp']" in r.stderr and "valid keys:" in r.stderr, r.stderr
    assert "rpm" in r.stderr.split("valid keys:")[1]
    # in a group
    d = ci_sweep()
    d["groups"][0]["gird"] = {}
    p.write_text(json.dumps(d, indent=1))
    line = next(i for i, ln in enumerate(p.read_text().splitlines(), 1) if '"gird"' in ln)
    r = sweep_cli(p, tmp_path)
    assert r.returncode == 2 and f"{p}:{line}:" in r.stderr and "grid, random" in r.stderr


def test_out_of_range_sweep_value_names_variable_and_range(tmp_path):
    d = ci_sweep()
    d["base"]["plant"] = {**d["base"].get("plant", {}), "T_sigma": 20.0}
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(d, indent=1))
    r = sweep_cli(p, tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "DrillStringPlant parameter T_sigma = 20.0 s is outside its range [0.0, 10.0]" in \
        r.stderr, r.stderr


def scenario_file(tmp_path, change) -> str:
    sc = json.loads((ROOT / "scenarios" / "S1_speed_step.json").read_text())
    change(sc)
    p = tmp_path / "S9_bad.json"
    p.write_text(json.dumps(sc, indent=1))
    return str(p)


def test_bad_scenario_files(tmp_path):
    p = tmp_path / "S9_broken.json"
    p.write_text('{"id": "S9",\n "duration": 4o}\n')
    with pytest.raises(InputError, match=rf"{p}:2:15: malformed JSON"):
        S.load(p)
    p = scenario_file(tmp_path, lambda sc: sc.update(windws={}))
    with pytest.raises(InputError, match=r"unknown key 'windws'; valid keys: id, title"):
        S.load(p)
    p = scenario_file(tmp_path, lambda sc: sc["cases"][1]["controller"].update(T=1.0))
    sc = S.load(p)
    with pytest.raises(InputError, match=r"DrillStringController parameter T = 1.0 s is "
                       r"outside its range \[0.0001, 0.1\]"):
        S.check_scenario(sc, PLANT_FMU, CONTROLLER_FMU)
    p = scenario_file(tmp_path, lambda sc: sc["rig"]["plant"].update(l_dpp=100.0))
    with pytest.raises(InputError, match=r"DrillStringPlant has no variable 'l_dpp'"):
        S.check_scenario(S.load(p), PLANT_FMU, CONTROLLER_FMU)


def test_the_shipped_files_pass():
    for sc in S.all_scenarios():
        S.check_scenario(sc, PLANT_FMU, CONTROLLER_FMU)
    for f in ("default.json", "ci.json"):
        W.check_cases(W.load(ROOT / "sweeps" / f))
