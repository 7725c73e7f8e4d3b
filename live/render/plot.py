"""The right hand's trajectories in the x-y plane, one panel per segment, like
the paper's Figure 10: the path coloured by speed, keyframes marked by kind,
the reach circle of the working plane, the sweep direction.

Needs matplotlib (Agg: no display), an optional extra: ``pip install
'live-motion[plot]'``. Only ``live.commands.render`` calls it.
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np

from live.errors import UsageError
from live.midi.notes import Note
from live.motion.keyframes import Kind
from live.motion.motion_plan import MotionPlan
from live.motion.reach import body_frame

MARKERS = {  # kind -> (marker, size, face, label)
    Kind.BEAT: ("v", 70, "#c0392b", "beat"),
    Kind.REST: ("s", 46, "white", "rest"),
    Kind.REGULAR: ("o", 30, "#2c3e50", "regular"),
}
NOTE_NAMES = ("C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B")


def note_name(pitch: int | None) -> str:
    return "rest" if pitch is None else f"{NOTE_NAMES[pitch % 12]}{pitch // 12 - 1}"


def require_matplotlib() -> None:
    """Refuse ``--plot`` in one line, before any work, when matplotlib is missing."""
    if importlib.util.find_spec("matplotlib") is None:
        raise UsageError("--plot needs matplotlib: pip install 'live-motion[plot]'")


def plot_trajectories(plan: MotionPlan, notes: tuple[Note, ...], path: str | Path,
                      title: str, count: int = 6, samples: int = 600) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    plans = plan.plans[:count]
    if not plans:
        raise ValueError("nothing to plot: the plan has no segments")
    cols = min(3, len(plans))
    rows = math.ceil(len(plans) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.8 * cols + 1.0, 2.9 * rows + 1.2),
                             squeeze=False, sharex=True, sharey=True, layout="constrained")
    frame = body_frame(plan.rig, plans[0].params)
    paths = [plan.world_right(np.linspace(p.start_s, p.end_s, samples)) for p in plans]
    speeds = [np.linalg.norm(np.gradient(xy, (p.end_s - p.start_s) / (samples - 1), axis=0),
                             axis=1) for p, xy in zip(plans, paths, strict=True)]
    vmax = max(float(np.percentile(np.concatenate(speeds), 98)), 1e-6)
    sx, sy = frame.shoulder[0], frame.shoulder[1]
    line: LineCollection | None = None
    for k, (p, xy, speed) in enumerate(zip(plans, paths, speeds, strict=True)):
        ax = axes[k // cols][k % cols]
        ax.add_patch(Circle((sx, sy), frame.plane_radius, color="#3498db", alpha=0.07,
                            zorder=0))
        ax.add_patch(Circle((sx, sy), frame.plane_radius, fill=False, ls="--", lw=0.8,
                            color="#3498db", zorder=0))
        ax.plot([sx], [sy], marker="+", color="#3498db", ms=9)
        seg = np.stack([xy[:-1, :2], xy[1:, :2]], axis=1)
        line = LineCollection(list(seg), cmap="viridis", norm=Normalize(0.0, vmax), lw=2.2)
        line.set_array(speed[:-1])
        ax.add_collection(line)
        kf = p.keyframes
        for kind, (marker, size, face, _label) in MARKERS.items():
            sel = kf.kinds == kind
            ax.scatter(kf.points[sel, 0], kf.points[sel, 1], marker=marker, s=size, c=face,
                       edgecolors="#2c3e50", linewidths=0.8, zorder=3)
        for j, (x, y) in enumerate(kf.points[:, :2]):
            ax.annotate(note_name(notes[p.note_start + j].pitch), (x, y), textcoords="offset points",
                        xytext=(0, 7), ha="center", fontsize=6.5, color="#555555")
        arrow = "\u2192" if p.direction > 0 else "\u2190"
        extra = "" if p.y_factor >= 0.999 else f", y x{p.y_factor:.2f}"
        ax.set_title(f"segment {p.index + 1}  {arrow}  notes {p.note_start}-"
                     f"{p.note_start + len(kf) - 1}\n{p.start_s:.2f}-{p.end_s:.2f} s{extra}",
                     fontsize=9)
        ax.set_aspect("equal")
        ax.grid(alpha=0.25)
    for k in range(len(plans), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    pad = 0.04
    xs = np.concatenate([xy[:, 0] for xy in paths])
    ys = np.concatenate([xy[:, 1] for xy in paths])
    axes[0][0].set_xlim(xs.min() - pad, xs.max() + pad)
    axes[0][0].set_ylim(min(ys.min(), sy) - pad, max(ys.max(), sy) + 1.5 * pad)
    for ax in axes[-1]:
        ax.set_xlabel("x (m)  \u2190 character's right | left \u2192")
    for row in axes:
        row[0].set_ylabel("height y (m)")
    handles = [Line2D([], [], ls="", marker=m, ms=math.sqrt(s), markerfacecolor=f,
                      markeredgecolor="#2c3e50", label=lab) for m, s, f, lab in MARKERS.values()]
    handles.append(Line2D([], [], ls="--", color="#3498db", label="reach in the hand's plane"))
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), frameon=False,
               fontsize=9)
    assert line is not None  # plans is not empty
    cbar = fig.colorbar(line, ax=axes, shrink=0.9, aspect=30)
    cbar.set_label("wrist speed (m/s)")
    fig.suptitle(title, fontsize=11)
    fig.savefig(path, dpi=110)
    plt.close(fig)
