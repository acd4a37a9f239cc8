"""Report of a sweep's results: heat maps and the robustness table.

    python -m drillsim.sweep_report out/sweep/default.parquet --out out/sweep

Writes
- `sss_<group>.png`: heat maps of the stick-slip severity SSS (design §9) over string length x
  WoB, one panel per controller mode, for every group that is a grid over l_dp and WoB
  (median over any other parameter the group varies; cells without a case stay blank);
- `robustness.md` and `robustness.csv`: per group and mode (and auto-tune on/off where the
  group has both), the number of cases, the fraction of stick-slip-free cases (the verdict
  of `drillsim.metrics.stick_slip_free` over the settled window: SSS < 0.1, mean bit speed
  within 5 % of the reference, torque command peak-to-peak below 20 kN.m), the fraction
  with SSS < 0.1 alone, the fraction of unhealthy loops, worst and median SSS, median IAE of
  omega_1, worst peak string torque, worst command peak-to-peak, median estimator RMS error
  and stuck fraction. Only cases with status `ok` enter the statistics; the others (errors,
  auto-tuning that did not complete) are counted in their own column, never as results.
  The heat-map titles give the same verdict's share.
"""
from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import List, Optional

import numpy as np

from . import metrics as M
from .metrics import M_CMD_P2P_MAX, SPEED_TOL, SSS_FREE

MODE_NAMES = {4: "mode 4 (stiff PI)", 1: "mode 1 (PI + torque feedback)",
              5: "mode 5 (soft speed)"}
SSS_CLIP = 2.0  # colour scale top; stuck bits (SSS -> inf) show at the top colour


def _slug(s: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", s.lower()).strip("_")


def free(df) -> np.ndarray:
    """The stick-slip-free verdict of every row (drillsim.metrics.stick_slip_free)."""
    return np.asarray(M.stick_slip_free(df.SSS.to_numpy(), df.speed_error.to_numpy(),
                                        df.m_1R_p2p.to_numpy()), dtype=bool)


def heatmaps(df, out: Path) -> List[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[df.status == "ok"]
    written = []
    for group, g in ok.groupby("group", sort=False):
        ls, ws = np.sort(g.l_dp.unique()), np.sort(g.WoB.unique())
        # a grid over both (random groups have as many distinct values as cases)
        if not (3 <= len(ls) <= 40 and 3 <= len(ws) <= 40):
            continue
        modes = sorted(g["mode"].unique())
        fig, axes = plt.subplots(1, len(modes), figsize=(4.6 * len(modes), 4.0),
                                 squeeze=False, constrained_layout=True)
        im = None
        for ax, mode in zip(axes[0], modes):
            gm = g[g["mode"] == mode]
            z = np.full((len(ws), len(ls)), np.nan)
            for (i, w), (j, l) in ((a, b) for a in enumerate(ws) for b in enumerate(ls)):
                v = gm.SSS[(gm.WoB == w) & (gm.l_dp == l)]
                if len(v):
                    z[i, j] = min(float(np.median(v)), SSS_CLIP)
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="magma_r", vmin=0.0,
                           vmax=SSS_CLIP, interpolation="nearest")
            if np.isfinite(z).sum() >= 4 and np.nanmin(z) < SSS_FREE < np.nanmax(z):
                ax.contour(np.ma.masked_invalid(z), levels=[SSS_FREE], colors="c",
                           linewidths=1.5)
            ax.set_xticks(range(len(ls)), [f"{x / 1000:g}" for x in ls], fontsize=8)
            ax.set_yticks(range(len(ws)), [f"{x:g}" for x in ws], fontsize=8)
            ax.set_xlabel("drill-pipe length l_dp (km)")
            ax.set_ylabel("WoB (t)")
            share = float(np.mean(free(gm))) if len(gm) else float("nan")
            ax.set_title(f"{MODE_NAMES.get(int(mode), f'mode {mode}')}\n"
                         f"stick-slip-free {100 * share:.0f} % of {len(gm)}", fontsize=9)
        fig.colorbar(im, ax=axes[0].tolist(), label=f"SSS (clipped at {SSS_CLIP:g}); "
                     f"cyan: SSS = {SSS_FREE:g}")
        fig.suptitle(f"Stick-slip severity, group '{group}'", fontsize=10)
        p = out / f"sss_{_slug(group)}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)
    return written


def robustness_table(df):
    import pandas as pd

    rows = []
    keys = ["group", "mode", "autotune"]
    for (group, mode, at), g in df.groupby(keys, sort=False):
        ok = g[g.status == "ok"]
        sss = ok.SSS.to_numpy()
        healthy = np.asarray(M.healthy(ok.speed_error.to_numpy(), ok.m_1R_p2p.to_numpy()),
                             dtype=bool)
        rows.append({
            "group": group, "mode": int(mode), "autotune": bool(at), "cases": len(g),
            "not ok": int(len(g) - len(ok)),
            "stick-slip-free": float(np.mean(free(ok))) if len(ok) else np.nan,
            "SSS < 0.1 only": float(np.mean(sss < SSS_FREE)) if len(ok) else np.nan,
            "unhealthy": float(np.mean(~healthy)) if len(ok) else np.nan,
            "worst SSS": float(np.max(sss)) if len(ok) else np.nan,
            "median SSS": float(np.median(sss)) if len(ok) else np.nan,
            "median IAE omega_1 (rad)": float(np.median(ok.IAE_omega_1)) if len(ok) else np.nan,
            "worst m_peak (kN.m)": float(np.max(ok.m_peak)) / 1e3 if len(ok) else np.nan,
            "worst m_1R p-p (kN.m)": float(np.max(ok.m_1R_p2p)) / 1e3 if len(ok) else np.nan,
            "median estimator RMS (kN.m)": float(np.median(ok.estimator_rms)) / 1e3
            if len(ok) else np.nan,
            "median stuck fraction": float(np.median(ok.stuck_fraction)) if len(ok) else np.nan,
        })
    t = pd.DataFrame(rows)
    # the groups where auto-tuning is not varied need no autotune column entry
    return t.sort_values(["group", "mode", "autotune"], kind="stable").reset_index(drop=True)


def _markdown(t) -> str:
    cols = list(t.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in t.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            if c in ("stick-slip-free", "SSS < 0.1 only", "unhealthy"):
                cells.append(f"{100 * v:.0f} %" if v == v else "-")
            elif isinstance(v, (bool, np.bool_)):
                cells.append("on" if v else "off")
            elif isinstance(v, (float, np.floating)):
                cells.append("-" if v != v else ("inf" if np.isinf(v) else f"{v:.3g}"))
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def report(parquet: Path, out: Path) -> dict:
    import pandas as pd

    df = pd.read_parquet(parquet)
    out.mkdir(parents=True, exist_ok=True)
    maps = heatmaps(df, out)
    t = robustness_table(df)
    t.to_csv(out / "robustness.csv", index=False)
    status = df.status.value_counts().to_dict()
    wall = float(df.wall_s.sum())
    md = [f"# Sweep report: {parquet}", "",
          f"{len(df)} cases; status: " + ", ".join(f"{k} {v}" for k, v in status.items()) + ".",
          f"Simulation time per case: median {df.wall_s.median():.2f} s, total {wall:.0f} "
          "CPU-s.", "",
          f"Stick-slip-free: over the settled window SSS < {SSS_FREE:g} (design §9) and a healthy "
          f"loop: mean bit speed within {100 * SPEED_TOL:g} % of the reference and torque "
          f"command m_1R peak-to-peak below {M_CMD_P2P_MAX / 1e3:g} kN.m "
          "(`drillsim.metrics.stick_slip_free`); `SSS < 0.1 only` is the share by SSS "
          "alone, `unhealthy` the share failing the speed or command condition. "
          "Statistics over the cases with status ok; `not ok` counts the others.", "",
          _markdown(t), ""]
    md += [f"![{p.stem}]({p.name})" for p in maps]
    (out / "robustness.md").write_text("\n".join(md) + "\n")
    return {"heatmaps": maps, "table": t, "status": status}


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillsim.sweep_report")
    ap.add_argument("parquet")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    r = report(Path(a.parquet), Path(a.out))
    print((Path(a.out) / "robustness.md").read_text())
    for p in r["heatmaps"]:
        print("wrote", p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
