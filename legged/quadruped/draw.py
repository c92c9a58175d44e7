"""Pictures of a quadruped episode: gait diagram (PNG) and stick-figure animation (GIF).

Both are drawn from the recorded ``Episode`` alone (torso pose + joint
angles, forward kinematics), never from a live space, so a saved champion's
replay can be drawn anywhere.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from legged.quadruped.body import hip_anchor, segment_lengths
from legged.quadruped.episode import Episode
from legged.quadruped.gait import footfalls
from legged.quadruped.spec import (
    JOINT_TYPE_NAMES,
    LEG_NAMES,
    N_JOINT_TYPES,
    N_LEGS,
    QuadrupedSpec,
)

LEG_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e")


def leg_points(spec: QuadrupedSpec, torso: np.ndarray, angles: np.ndarray,
               leg: int) -> np.ndarray:
    """(4, 2) world points hip, knee, ankle, foot tip of ``leg`` (forward kinematics)."""
    x, y, pitch = torso
    c, s = math.cos(pitch), math.sin(pitch)
    hx, hy = hip_anchor(spec, leg)
    pts = [(x + c * hx - s * hy, y + s * hx + c * hy)]
    absolute = pitch
    for t, length in enumerate(segment_lengths(spec)):
        absolute += angles[leg * N_JOINT_TYPES + t]
        px, py = pts[-1]
        pts.append((px + length * math.sin(absolute), py - length * math.cos(absolute)))
    return np.array(pts)


def torso_corners(spec: QuadrupedSpec, torso: np.ndarray) -> np.ndarray:
    """(4, 2) world corners of the torso box."""
    x, y, pitch = torso
    c, s = math.cos(pitch), math.sin(pitch)
    a, b = 0.5 * spec.torso_length, 0.5 * spec.torso_height
    local = [(-a, -b), (a, -b), (a, b), (-a, b)]
    return np.array([(x + c * u - s * v, y + s * u + c * v) for u, v in local])


def gait_diagram(ep: Episode, spec: QuadrupedSpec, path: Path, title: str = "") -> Path:
    """Joint angles over time (one panel per joint type) and the footfall pattern."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.arange(ep.n_steps) * ep.dt
    fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    for jt in range(N_JOINT_TYPES):
        ax = axes[jt]
        for leg in range(N_LEGS):
            ax.plot(t, ep.angles[:, leg * N_JOINT_TYPES + jt], color=LEG_COLOURS[leg],
                    lw=1.2, label=LEG_NAMES[leg])
        ax.set_ylabel(f"{JOINT_TYPE_NAMES[jt]} (rad)")
    axes[0].legend(ncol=4, fontsize=8, loc="upper right")
    ff = footfalls(ep)
    ax = axes[3]
    for leg in range(N_LEGS):
        on = ff[:, leg]
        starts = np.flatnonzero(on & ~np.r_[False, on[:-1]])
        ends = np.flatnonzero(on & ~np.r_[on[1:], False])
        ax.broken_barh([(t[s], t[e] - t[s] + ep.dt) for s, e in zip(starts, ends, strict=True)],
                       (leg - 0.4, 0.8), color=LEG_COLOURS[leg])
    ax.set_yticks(range(N_LEGS), LEG_NAMES)
    ax.set_ylabel("stance")
    ax.set_xlabel("time (s)")
    if ep.fell:
        for a in axes:
            a.axvline(ep.fall_step * ep.dt, color="k", ls="--", lw=1)
    fig.suptitle(title or "quadruped gait")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def animation(ep: Episode, spec: QuadrupedSpec, path: Path, mode: str = "ground",
              every: int = 2, size: tuple[int, int] = (480, 240)) -> Path:
    """Stick-figure GIF of the episode (one frame every ``every`` control steps)."""
    from PIL import Image, ImageDraw

    w, h = size
    scale = h / 0.45                        # px per m; 0.45 m of height in view
    frames = []
    for k in range(0, ep.n_steps, every):
        img = Image.new("RGB", size, "white")
        d = ImageDraw.Draw(img)
        cx = ep.torso[k, 0]
        cy = ep.torso[k, 1] if mode == "air" else 0.0
        oy = 0.5 * h if mode == "air" else h - 20

        def px(p: np.ndarray, cx: float = cx, cy: float = cy, oy: float = oy) -> tuple:
            return (0.5 * w + (p[0] - cx) * scale, oy - (p[1] - cy) * scale)

        if mode == "ground":
            d.line([(0, oy), (w, oy)], fill="#888888", width=2)
            tick = 0.1
            x0 = math.floor((cx - 0.5 * w / scale) / tick) * tick
            for i in range(int(w / scale / tick) + 2):
                gx = x0 + i * tick
                q = px(np.array([gx, 0.0]))
                d.line([q, (q[0], q[1] + 6)], fill="#888888")
        corners = [px(c) for c in torso_corners(spec, ep.torso[k])]
        d.polygon(corners, outline="black", fill="#dddddd")
        for leg in range(N_LEGS):
            pts = [px(p) for p in leg_points(spec, ep.torso[k], ep.angles[k], leg)]
            d.line(pts, fill=LEG_COLOURS[leg], width=3)
        d.text((5, 5), f"t = {k * ep.dt:5.2f} s  x = {ep.torso[k, 0] - ep.start_x:+.3f} m",
               fill="black")
        frames.append(img)
    path = Path(path)
    frames[0].save(path, save_all=True, append_images=frames[1:],
                   duration=int(1000 * ep.dt * every), loop=0)
    return path
