"""The batch at a glance: success rate per scenario and mode with its 95% Wilson
interval, and how long the successful runs took (completion time where runs report
it, else the simulated execution time)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MODE_COLOURS = {"parallel": "#2b7bba", "sequential": "#e08a2c"}


def batch_figure(table: dict):
    """A matplotlib Figure of the table (rows and runs as run_batch returns them)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    rows = table["rows"]
    labels = [f"{r['scenario']}\n{r['mode']}" for r in rows]
    colours = [MODE_COLOURS.get(r["mode"], "#777777") for r in rows]
    x = np.arange(len(rows))
    fig = Figure(figsize=(max(8.0, 2.4 * len(rows) + 2.0), 4.5), layout="constrained")
    rate_ax, time_ax = fig.subplots(1, 2)

    rates = np.array([r["success_rate"] for r in rows])
    ci = np.array([r["success_ci"] for r in rows]).reshape(-1, 2)
    rate_ax.bar(x, rates, color=colours, width=0.6)
    rate_ax.errorbar(x, rates, yerr=[rates - ci[:, 0], ci[:, 1] - rates], fmt="none",
                     ecolor="black", capsize=6, linewidth=1.2)
    for xi, r in zip(x, rows, strict=True):
        done = round(r["success_rate"] * r["runs"])
        rate_ax.annotate(f"{done}/{r['runs']}", (xi, 0.02), ha="center",
                         color="white", fontsize=9, weight="bold")
    rate_ax.set(ylim=(0, 1.05), ylabel="success rate", title="success rate (95% Wilson CI)")
    rate_ax.set_xticks(x, labels, fontsize=8)

    times, what = _times(table)
    rng = np.random.default_rng(0)  # the dots' jitter: the same picture for the same table
    for xi, ts, colour in zip(x, times, colours, strict=True):
        if ts:
            time_ax.boxplot([ts], positions=[xi], widths=0.5, showfliers=False,
                            medianprops={"color": "black"})
            time_ax.scatter(xi + rng.uniform(-0.15, 0.15, len(ts)), ts, s=14,
                            color=colour, alpha=0.8, zorder=3)
    time_ax.set(ylabel=f"{what} (s)", title=f"{what} of successful runs",
                xlim=(-0.6, len(rows) - 0.4))
    time_ax.set_xticks(x, labels, fontsize=8)
    return fig


def write_batch_plot(path: str | Path, table: dict) -> None:
    batch_figure(table).savefig(path, dpi=110)


def _runs_of(table: dict, row: dict) -> list[dict]:
    return [r for r in table["runs"]
            if r["scenario"] == row["scenario"] and r["mode"] == row["mode"]]


def _times(table: dict) -> tuple[list[list[float]], str]:
    ok = [r for r in table["runs"] if r["execution"]["success"]]
    key, what = ("completion_time_s", "completion time")
    if not ok or any(r["execution"].get(key) is None for r in ok):
        key, what = "sim_time_s", "execution time"
    return [[r["execution"][key] for r in _runs_of(table, row) if r["execution"]["success"]]
            for row in table["rows"]], what
