"""``render_mode="rgb_array"``: the world drawn by ``swarm.plots.draw_arena`` into an array."""

from __future__ import annotations

from typing import Any

import numpy as np

from swarm.plots import _plt, draw_arena


class FrameRenderer:
    """One off-screen figure, redrawn for every frame: (H, W, 3) uint8 arrays."""

    def __init__(self, scenario: Any, size_px: int = 400) -> None:
        self.scenario = scenario
        plt = _plt()
        dpi = 100
        self.fig, self.ax = plt.subplots(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
        self.fig.subplots_adjust(0.01, 0.01, 0.99, 0.94)

    def frame(self, sim: Any) -> np.ndarray:
        """The current state of ``sim`` (a ``ForagingSim``) as an RGB array."""
        w = sim.world
        sim.measure()
        self.ax.clear()
        frame = {"robot_xy": w.robots.xy, "robot_theta": w.robots.theta,
                 "puck_xy": w.pucks.xy, "puck_cluster": w.labels, "puck_level": w.pucks.level}
        draw_arena(self.ax, self.scenario, frame,
                   title=f"t = {sim.step_count * w.wp.control_dt:.1f} s, {sim.n_clusters} clusters")
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        _plt().close(self.fig)
