"""The evaluation's summary: success rate with a Wilson interval, failures by kind, a
heat map per task of where blocks stood in failed vs successful runs, the worst runs'
camera images with the detected boxes; ``report.json`` and ``report.html``."""

from __future__ import annotations

import html
import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from iropro_drake.evaluation.outcomes import RunKind
from iropro_drake.evaluation.tables import working_area
from iropro_drake.positions import marked_positions

Z_95 = 1.959964
WORST_SHOWN = 6
HEAT_BINS = (8, 14)  # x, y
# Worst first: a broken run, then a failed execution, then a refusal.
SEVERITY = (RunKind.ERROR, RunKind.FAILED, RunKind.OUT_OF_REACH, RunKind.UNSOLVABLE)


def wilson_interval(successes: int, runs: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a success rate (sound near 0 and 1, unlike p ± z·se)."""
    if runs == 0:
        return (0.0, 1.0)
    p = successes / runs
    centre = (p + z * z / (2 * runs)) / (1 + z * z / runs)
    half = z * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / (1 + z * z / runs)
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate(records: Sequence[Mapping]) -> dict:
    ok = sum(r["kind"] == RunKind.GOAL_SEEN for r in records)
    low, high = wilson_interval(ok, len(records))
    return {"runs": len(records), "goal_seen": ok,
            "success_rate": round(ok / len(records), 4) if records else None,
            "ci95": [round(low, 4), round(high, 4)]}


def worst_runs(records: Iterable[Mapping], count: int = WORST_SHOWN) -> list[Mapping]:
    """Runs that did not reach the goal, worst kind first, then the longest."""
    bad = [r for r in records if r["kind"] != RunKind.GOAL_SEEN]
    order = {kind.value: i for i, kind in enumerate(SEVERITY)}
    return sorted(bad, key=lambda r: (order.get(r["kind"], 0), -r.get("wall_seconds", 0),
                                      r["run_id"]))[:count]


def summarize(records: Sequence[Mapping]) -> dict:
    """Everything report.json says about the runs (pure)."""
    by_task: dict[str, list] = {}
    by_fault: dict[str, list] = {}
    for r in records:
        by_task.setdefault(r["task"], []).append(r)
        by_fault.setdefault(r["fault"], []).append(r)
    walls = [r.get("wall_seconds", 0.0) for r in records]
    reasons = Counter(r.get("reason") for r in records if r["kind"] != RunKind.GOAL_SEEN)
    return {**rate(records),
            "by_kind": dict(sorted(Counter(r["kind"] for r in records).items())),
            "by_task": {t: rate(rs) for t, rs in sorted(by_task.items())},
            "by_fault": {f: rate(rs) for f, rs in sorted(by_fault.items())},
            "top_reasons": [{"reason": k, "runs": v} for k, v in reasons.most_common(5)],
            "run_wall_seconds": {"mean": round(float(np.mean(walls)), 3) if walls else None,
                                 "total": round(float(np.sum(walls)), 2)},
            "worst": [r["run_id"] for r in worst_runs(records)]}


def heat_counts(records: Iterable[Mapping], task: str, *, succeeded: bool) -> np.ndarray:
    """How often a block stood in each cell of the working area (x bins, y bins)."""
    (x0, x1), (y0, y1) = working_area()
    xs, ys = [], []
    for r in records:
        if r["task"] == task and (r["kind"] == RunKind.GOAL_SEEN) == succeeded:
            for p in r["placements"]:
                xs.append(p["xy"][0])
                ys.append(p["xy"][1])
    counts, _, _ = np.histogram2d(xs, ys, bins=HEAT_BINS, range=((x0, x1), (y0, y1)))
    return counts


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    return plt


def draw_heat_map(records: Sequence[Mapping], task: str, path: Path) -> None:
    """Two panels over the table as the robot faces it: failed runs, successful runs."""
    plt = _pyplot()
    (x0, x1), (y0, y1) = working_area()
    fig, axes = plt.subplots(1, 2, figsize=(10, 2.9), sharey=True)
    for ax, succeeded, title, cmap in ((axes[0], False, "failed", "Reds"),
                                       (axes[1], True, "goal seen", "Greens")):
        counts = heat_counts(records, task, succeeded=succeeded)
        runs = sum(1 for r in records if r["task"] == task
                   and (r["kind"] == RunKind.GOAL_SEEN) == succeeded)
        # y to the left as seen from the robot: image x = -y, image up = +x.
        ax.imshow(counts, origin="lower", cmap=cmap, aspect="equal",
                  extent=(y0, y1, x0, x1))
        for p in marked_positions():
            ax.plot(p.xy[1], p.xy[0], "s", mfc="none", mec="k", ms=10)
            ax.annotate(p.name, (p.xy[1], p.xy[0]), xytext=(6, 6), textcoords="offset points")
        ax.invert_xaxis()
        ax.set_title(f"task {task}: {title} ({runs} runs)")
        ax.set_xlabel("y (m)")
    axes[0].set_ylabel("x (m)")
    fig.tight_layout()
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)


def draw_worst_run(record: Mapping, out: Path) -> str | None:
    """The run's camera image with each detected block's top face outlined."""
    if not record.get("image") or not (out / record["image"]).is_file():
        return None
    plt = _pyplot()
    image = plt.imread(out / record["image"])
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.imshow(image)
    for box in record.get("seen", []):
        corners = np.array(box["corners_px"] + box["corners_px"][:1])
        ax.plot(corners[:, 0], corners[:, 1], "-", color="yellow", lw=1.5)
        ax.annotate(box["name"], corners[0], color="yellow", fontsize=8)
    ax.set_axis_off()
    ax.set_title(f"{record['run_id']}: {record['kind']}", fontsize=9)
    relative = f"worst-{record['run_id']}.png"
    fig.savefig(out / relative, dpi=80, bbox_inches="tight")
    plt.close(fig)
    return relative


def write_report(out: Path, records: Sequence[Mapping], extra: Mapping) -> dict:
    """``out/report.json`` and ``out/report.html`` (with their pictures); the summary."""
    records = sorted(records, key=lambda r: r["run_id"])
    summary = {**summarize(records), **extra}
    maps = {}
    for task in sorted({r["task"] for r in records}):
        maps[task] = f"heatmap-task{task}.png"
        draw_heat_map(records, task, out / maps[task])
    pictures = {r["run_id"]: draw_worst_run(r, out) for r in worst_runs(records)}
    summary["heat_maps"] = maps
    (out / "report.json").write_text(json.dumps(summary, indent=1, sort_keys=True))
    (out / "report.html").write_text(_html(summary, records, maps, pictures))
    return summary


def _html(summary, records, maps, pictures) -> str:
    e = html.escape
    low, high = summary["ci95"]
    rate_text = ("—" if summary["success_rate"] is None
                 else f"{summary['success_rate']:.0%} (95 % CI {low:.0%}–{high:.0%})")
    rows = "".join(f"<tr><td>{e(k)}</td><td>{v}</td></tr>"
                   for k, v in summary["by_kind"].items())
    by_id = {r["run_id"]: r for r in records}
    worst = "".join(
        f"<figure><figcaption>{e(run)} task {e(by_id[run]['task'])}, fault "
        f"{e(by_id[run]['fault'])}, seed {by_id[run]['seed']}: {e(by_id[run]['kind'])} — "
        f"{e(str(by_id[run].get('reason')))}</figcaption>"
        + (f"<img src='{e(p)}' alt='camera image of {e(run)}'>" if p else "") + "</figure>"
        for run, p in pictures.items())
    heat = "".join(f"<h3>Task {e(t)}</h3><img src='{e(p)}' alt='heat map of task {e(t)}'>"
                   for t, p in maps.items())
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>iropro eval</title>"
            f"</head><body><h1>Evaluation: {summary['runs']} runs</h1>"
            f"<p>Goal seen: {summary['goal_seen']} of {summary['runs']}: {rate_text}; "
            f"camera: {e(str(summary.get('sensor', 'ideal')))}</p>"
            f"<h2>Outcomes by kind</h2><table>{rows}</table>"
            f"<h2>Where blocks stood</h2>{heat}<h2>Worst runs</h2>{worst}"
            f"<p>Replay one: <code>iropro eval --replay DIR RUN_ID</code></p></body></html>")
