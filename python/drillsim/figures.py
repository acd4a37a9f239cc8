"""Figures of `make demo`: a grid of panels per scenario, speeds in rpm, torques in kN.m, one
legend per row of panels placed outside the axes (it never covers a curve).

Layout: a scenario with at most four cases gets one column per case and one row per signal
group of the scenario's `plots` (speed, torque, ...). A scenario whose case labels are a full
cross product "A, B" (S2: "mode 1, 60 rpm") gets one block of rows per A (controller mode),
one row per signal group inside the block, and one column per B. Panels showing the same
signal group share the y axis across the figure when their ranges are comparable, so the
modes compare at a glance. A scenario with `variants` (S5) gets one panel per variant with one
curve per case of it.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .scenarios import RPM

DPI = 100

# signal (without the "plant."/"controller." prefix) -> legend label, paper symbols
LABELS = {
    "omega_1": r"$\omega_1$ motor",
    "omega_2": r"$\omega_2$ bit",
    "omega_R": r"$\omega_R$ reference",
    "m": r"$m$ string torque (top)",
    "m_hat": r"$\hat{m}$ estimate",
    "m_1": r"$m_1$ motor torque",
    "m_f2": r"$m_{f2}$ bit friction",
    "M_max": r"$M_{max}$ torque limit",
    "P_1": r"$P_1$ motor power",
    "autotune_state": "autotune_state",
    "backspin_state": "backspin_state",
    "Omega_01_hat": r"$\hat{\Omega}_{01}$",
    "Omega_02_hat": r"$\hat{\Omega}_{02}$",
    "bit_stuck": "bit_stuck",
}
# quantity of a signal, by its name: (axis label, scale from SI)
QUANTITIES = {
    "omega": ("speed (rpm)", 1 / RPM),
    "m": ("torque (kN.m)", 1e-3),
    "M": ("torque (kN.m)", 1e-3),
    "P": ("power (kW)", 1e-3),
    "Omega": ("frequency (rad/s)", 1.0),
}
COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
MODE_COLORS = {0: "#7f7f7f", 1: "#1f77b4", 2: "#d62728"}


def quantity(signal: str) -> Tuple[str, float]:
    short = signal.split(".", 1)[-1]
    if short.endswith("_state") or short == "bit_stuck":
        return "state (-)", 1.0
    return QUANTITIES.get(short.split("_")[0], ("", 1.0))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9,
                         "legend.fontsize": 8, "lines.linewidth": 0.9})
    return plt


def case_grid(labels: Sequence[str]) -> Optional[Tuple[List[str], List[str]]]:
    """(row keys, column keys) when the labels are the full cross product "A, B" of more
    than four cases, else None."""
    parts = [lab.split(", ", 1) for lab in labels]
    if len(labels) <= 4 or any(len(p) != 2 for p in parts):
        return None
    rows = list(dict.fromkeys(p[0] for p in parts))
    cols = list(dict.fromkeys(p[1] for p in parts))
    if len(rows) * len(cols) != len(labels) or len(set(map(tuple, parts))) != len(labels):
        return None
    return rows, cols


def _draw(ax, run, group: Sequence[str]) -> None:
    t = run.result.t
    for k, sig in enumerate(group):
        _, scale = quantity(sig)
        short = sig.split(".", 1)[1]
        # estimates dashed: they lie on the signal they estimate when they are good
        ax.plot(t, run.result[sig] * scale, color=COLORS[k % len(COLORS)],
                ls="--" if short.endswith("_hat") else "-", label=LABELS.get(short, short))
    ax.grid(alpha=0.3)
    ax.margins(x=0)


def _legend_right(ax) -> None:
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              frameon=False)


SHARE_RATIO = 5.0


def _share_y(axes_by_group: Dict[int, list]) -> None:
    """One y range per group of panels, when their own ranges are comparable (within
    SHARE_RATIO): a shared axis would flatten the small curves next to, e.g., the start-up
    torque spike of the stiff PI."""
    for axes in axes_by_group.values():
        spans = [a.get_ylim()[1] - a.get_ylim()[0] for a in axes]
        if min(spans) <= 0 or max(spans) > SHARE_RATIO * min(spans):
            continue
        lo = min(a.get_ylim()[0] for a in axes)
        hi = max(a.get_ylim()[1] for a in axes)
        for a in axes:
            a.set_ylim(lo, hi)


def plot_scenario(sc: dict, runs: list, out: Path) -> List[str]:
    """Writes the scenario's figure(s) into `out`; returns the file names."""
    if "variants" in sc:
        return [plot_variants(sc, runs, out)]
    plt = _pyplot()
    groups = sc.get("plots", [["plant.omega_1", "plant.omega_2"]])
    grid = case_grid([r.label for r in runs])
    by_label = {r.label: r for r in runs}
    if grid is None:
        blocks, cols = [None], [r.label for r in runs]
    else:
        blocks, cols = grid
    nrows, ncols = len(blocks) * len(groups), len(cols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.8 * ncols + 2.2, 2.1 * nrows + 0.4),
                             sharex=True, squeeze=False, layout="constrained")
    same_quantity: Dict[int, list] = {}
    for b, block in enumerate(blocks):
        for g, group in enumerate(groups):
            i = b * len(groups) + g
            for j, col in enumerate(cols):
                ax = axes[i][j]
                run = by_label[col if block is None else f"{block}, {col}"]
                _draw(ax, run, group)
                same_quantity.setdefault(g, []).append(ax)
                if i == 0:
                    ax.set_title(col)
                if j == 0:
                    q = quantity(group[0])[0]
                    ax.set_ylabel(q if block is None else f"{block}\n{q}")
            _legend_right(axes[i][-1])
    # speeds and torques of one group on one scale; the auto-tuner's states and frequencies
    # keep their own
    _share_y({g: a for g, a in same_quantity.items()
              if quantity(groups[g][0])[0] in ("speed (rpm)", "torque (kN.m)")})
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    f = out / f"{sc['id']}.png"
    fig.savefig(f, dpi=DPI)
    plt.close(fig)
    return [f.name]


def plot_variants(sc: dict, runs: list, out: Path) -> str:
    """S5: one panel of bit speed per variant, one curve per controller mode."""
    plt = _pyplot()
    variants = [v["label"] for v in sc["variants"]]
    ncol = 3
    nrow = math.ceil(len(variants) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(12, 2.4 * nrow + 0.6), sharex=True,
                             sharey=True, squeeze=False, layout="constrained")
    handles: Dict[str, object] = {}
    for ax, v in zip(axes.flat, variants):
        for k, r in enumerate(x for x in runs if x.label.startswith(v + ",")):
            case = r.label.split(", ")[-1]
            mode = int(case.split()[-1]) if case.startswith("mode ") else None
            (h,) = ax.plot(r.result.t, r.result["plant.omega_2"] / RPM,
                           color=MODE_COLORS.get(mode, COLORS[k % len(COLORS)]), label=case)
            handles.setdefault(case, h)
        ax.set_title(v)
        ax.grid(alpha=0.3)
        ax.margins(x=0)
    for ax in list(axes.flat)[len(variants):]:
        ax.axis("off")
    for row in axes:
        row[0].set_ylabel(r"$\omega_2$ bit speed (rpm)")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.legend(list(handles.values()), list(handles), loc="outside upper center",
               ncol=len(handles), frameon=False)
    f = out / f"{sc['id']}_omega_2.png"
    fig.savefig(f, dpi=DPI)
    plt.close(fig)
    return f.name


def plot_envelope(env: List[dict], out: Path) -> str:
    """S2 envelope: largest WoB without stick-slip per speed and mode."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    modes = sorted({e["mode"] for e in env})
    rpms = sorted({e["rpm"] for e in env})
    w = 0.8 / len(modes)
    for k, m in enumerate(modes):
        vals = [next(e["WoB"] for e in env if e["mode"] == m and e["rpm"] == r) for r in rpms]
        ax.bar(np.arange(len(rpms)) + (k - (len(modes) - 1) / 2) * w, vals, w,
               color=MODE_COLORS.get(m, COLORS[k % len(COLORS)]), label=f"mode {m}")
    ax.set_xticks(np.arange(len(rpms)), [f"{r:g} rpm" for r in rpms])
    ax.set_ylabel("largest WoB with SSS < 0.1 (t)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)
    ax.grid(alpha=0.3, axis="y")
    f = out / "S2_envelope.png"
    fig.savefig(f, dpi=DPI)
    plt.close(fig)
    return f.name
