"""Figures of a recorded Khepera episode: trajectory PNG and an animated GIF."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from legged.khepera.params import OUTSIDE, KheperaParams


def _arena(ax, p: KheperaParams) -> None:
    ax.plot([0, p.arena_w, p.arena_w, 0, 0], [0, 0, p.arena_h, p.arena_h, 0], "k-", lw=2)
    ax.set_xlim(-0.02, p.arena_w + 0.02)
    ax.set_ylim(-0.02, p.arena_h + 0.02)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def trajectory_png(traj: np.ndarray, obj: np.ndarray, p: KheperaParams, path: Path,
                   title: str) -> Path:
    """Path of the robot (colour = time), objects at start (grey) and end (red)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(7, 4.5))
    _arena(ax, p)
    for i in range(obj.shape[1]):
        ax.add_patch(Circle(obj[0, i, :2], p.r_object, color="0.75", zorder=1))
        if obj[-1, i, 2] != OUTSIDE:
            ax.add_patch(Circle(obj[-1, i, :2], p.r_object, fill=False, ec="r", zorder=3))
    sc = ax.scatter(traj[:, 0], traj[:, 1], c=np.arange(len(traj)) * p.dt, s=3,
                    cmap="viridis", zorder=2)
    held = traj[:, 5] >= 0
    ax.plot(traj[held, 0], traj[held, 1], ".", color="orange", ms=2, zorder=2,
            label="carrying")
    ax.add_patch(Circle(traj[0, :2], p.radius, fill=False, ec="b", label="start"))
    fig.colorbar(sc, ax=ax, label="time (s)")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectory_gif(traj: np.ndarray, obj: np.ndarray, p: KheperaParams, path: Path,
                   title: str, max_frames: int = 60) -> Path:
    """Animation of the episode (at most ``max_frames`` frames), via matplotlib + pillow."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(6, 3.8))
    _arena(ax, p)
    ax.set_title(title, fontsize=8)
    body = Circle(traj[0, :2], p.radius, fill=False, ec="b")
    ax.add_patch(body)
    (head,) = ax.plot([], [], "b-")
    objs = [Circle(obj[0, i, :2], p.r_object, color="0.5") for i in range(obj.shape[1])]
    for c in objs:
        ax.add_patch(c)
    every = max(1, -(-len(traj) // max_frames))
    frames = list(range(0, len(traj), every))

    def update(t):
        x, y, th = traj[t, :3]
        body.center = (x, y)
        body.set_edgecolor("orange" if traj[t, 5] >= 0 else "b")
        head.set_data([x, x + p.radius * np.cos(th)], [y, y + p.radius * np.sin(th)])
        for i, c in enumerate(objs):
            c.center = tuple(obj[t, i, :2])
            c.set_visible(obj[t, i, 2] != OUTSIDE)
            c.set_color("orange" if obj[t, i, 2] == 1 else "0.5")
        return [body, head, *objs]

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    anim.save(path, writer=PillowWriter(fps=max(1, int(round(1.0 / (p.dt * every))))))
    plt.close(fig)
    return path
