"""Input files (scenario and sweep JSON) read with clear errors instead of tracebacks.

A malformed file names the file, line and column; an unknown key names the valid keys (and
the line it stands on); a parameter value outside its range names the variable and the range
the FMU's modelDescription declares. Command-line entry points catch `InputError` and print
its message (`report_and_exit`)."""
from __future__ import annotations

import functools
import json
import math
import sys
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional


class InputError(Exception):
    """A bad input file; the message says where and why."""


def load_json(path: str | Path) -> Any:
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise InputError(f"{p}: cannot read: {e.strerror}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{p}:{e.lineno}:{e.colno}: malformed JSON: {e.msg}") from None


def _line_of(path: Optional[str | Path], key: str) -> str:
    """`:line` of the first occurrence of `"key"` in the file, or '' if not found."""
    if path is None:
        return ""
    try:
        for i, ln in enumerate(Path(path).read_text().splitlines(), 1):
            if f'"{key}"' in ln:
                return f":{i}"
    except OSError:
        pass
    return ""


def check_keys(path: Optional[str | Path], where: str, d: Mapping[str, Any],
               valid: Iterable[str]) -> None:
    """Refuses a key of `d` that is not in `valid`, naming the valid ones."""
    if not isinstance(d, Mapping):
        raise InputError(f"{path or '<input>'}: {where} must be an object, got "
                         f"{type(d).__name__}")
    valid = list(valid)
    for k in d:
        if k not in valid:
            raise InputError(f"{path or '<input>'}{_line_of(path, k)}: {where}: unknown key "
                             f"{k!r}; valid keys: {', '.join(valid)}")


@functools.lru_cache(maxsize=None)
def _variables(fmu_path: str) -> dict:
    from fmpy import read_model_description

    md = read_model_description(fmu_path)
    return {v.name: v for v in md.modelVariables}


def check_parameters(path: Optional[str | Path], which: str, params: Mapping[str, Any],
                     fmu_path: str | Path) -> None:
    """Each `name: value` of `params` must be a variable of the FMU whose value lies within
    its declared min/max (the FMU would refuse it at run time, mid-study)."""
    variables = _variables(str(fmu_path))
    for name, value in params.items():
        v = variables.get(name)
        if v is None:
            raise InputError(f"{path or '<input>'}{_line_of(path, name)}: {which} has no "
                             f"variable {name!r}; its variables: {', '.join(variables)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        if not (math.isfinite(value) and lo <= value <= hi):
            unit = f" {v.unit}" if getattr(v, "unit", None) else ""
            raise InputError(f"{path or '<input>'}{_line_of(path, name)}: {which} parameter "
                             f"{name} = {value!r}{unit} is outside its range [{v.min}, {v.max}]"
                             f"{unit} (modelDescription)")


def report_and_exit(e: InputError) -> int:
    print(f"error: {e}", file=sys.stderr)
    return 2
