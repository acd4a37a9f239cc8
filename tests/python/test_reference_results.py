"""The reference results beside each model (fmus/<id>/<id>_in.csv, <id>_ref.csv): each FMU's
default experiment on its input file reproduces them exactly, and the input files are those
of the closed loop of python/drillsim/refs.py (so each FMU alone repeats its part of it).

Exact, not within a tolerance: the FMUs integrate with a fixed internal step, without threads
or clocks, so the same binary on the same inputs gives bit-identical outputs, and the files
hold every number in round-trip form. An intended behaviour change rewrites them with
`make refs` in its own commit."""
from __future__ import annotations

import shutil

import pytest

from drillsim import refs

pytestmark = pytest.mark.usefixtures("plant_path", "controller_path")


@pytest.mark.parametrize("model_id", list(refs.FMUS))
def test_default_experiment_reproduces_the_reference(model_id):
    diffs = refs.compare(model_id)
    assert not diffs, "\n".join(diffs[:10])


def test_input_files_are_the_closed_loop():
    for model_id, rows in refs.closed_loop_inputs().items():
        names, file_rows = refs.read_csv(refs.input_path(model_id))
        assert names == [n for n, _ in refs.variables(refs.FMUS[model_id], "input")]
        assert file_rows == rows, f"{model_id}: input file differs from the closed loop"


def test_reference_covers_every_output_and_the_whole_experiment():
    for model_id, fmu in refs.FMUS.items():
        names, rows = refs.read_csv(refs.ref_path(model_id))
        assert names == [n for n, _ in refs.variables(fmu, "output")]
        start, stop, h = refs.default_experiment(fmu)
        assert float(rows[0][0]) == start
        assert float(rows[-1][0]) == pytest.approx(stop, abs=h * refs.OUTPUT_EVERY)
        assert len(rows) == int(round((stop - start) / h)) // refs.OUTPUT_EVERY + 1


def test_a_changed_reference_value_is_reported(tmp_path, monkeypatch):
    model_id = "DrillStringPlant"
    copy = tmp_path / f"{model_id}_ref.csv"
    shutil.copy(refs.ref_path(model_id), copy)
    lines = copy.read_text().splitlines()
    cells = lines[600].split(",")
    cells[2] = repr(float(cells[2]) * (1.0 + 1e-15) + 1e-300)
    lines[600] = ",".join(cells)
    copy.write_text("\n".join(lines) + "\n")
    monkeypatch.setattr(refs, "ref_path", lambda m: copy)
    diffs = refs.compare(model_id)
    assert len(diffs) == 1 and "omega_2" in diffs[0]
