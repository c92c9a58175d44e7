"""Animations of one run: pucks (coloured by cluster, outlined), robots, sensor sectors.

``animate(records, scenario, "run.gif")`` writes a GIF with Pillow and, when
ffmpeg is on the PATH, the same frames as an MP4. One frame per record; long
runs are thinned to ``max_frames`` evenly spaced records (the first and the
last always kept), so the file size does not grow with the run length.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np

from swarm.plots import _plt, clusters_label, draw_arena


def frame_indices(n_records: int, max_frames: int) -> np.ndarray:
    """Evenly spaced record indices, first and last included, at most ``max_frames``."""
    if n_records < 1:
        raise ValueError("a run has at least one record")
    if max_frames < 2:
        raise ValueError(f"max_frames must be >= 2, got {max_frames}")
    if n_records <= max_frames:
        return np.arange(n_records)
    return np.unique(np.round(np.linspace(0, n_records - 1, max_frames)).astype(np.int64))


def _as_trace(records: Any) -> dict[str, np.ndarray]:
    if isinstance(records, dict):
        return records
    names = ("time_s", "n_clusters", "largest", "n_held", "robot_xy", "robot_theta", "puck_xy",
             "puck_level", "puck_holder", "puck_cluster")
    return {n: np.asarray(getattr(records, n)) for n in names if hasattr(records, n)}


def animate(records: Any, scenario: Any, path: str | Path, *, fps: int = 10,
            max_frames: int = 200, mp4: bool = True, title: str = "",
            dpi: int = 80, progress: bool = False) -> list[Path]:
    """Write a GIF (and an MP4 next to it where ffmpeg exists) of a run's records.

    records: ``swarm.Records`` (``result.records``) or a dict of its arrays (a
    study trace). progress: a progress bar of the frames written (stderr).
    Returns the paths written.
    """
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    if fps < 1:
        raise ValueError(f"fps must be >= 1, got {fps}")
    trace = _as_trace(records)
    idx = frame_indices(len(trace["time_s"]), max_frames)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 5.3))

    def draw(j: int) -> list:
        k = int(idx[j])
        ax.clear()
        frame = {n: trace[n][k] for n in ("robot_xy", "robot_theta", "puck_xy", "puck_cluster")
                 if n in trace}
        t = float(trace["time_s"][k])
        nc = int(trace["n_clusters"][k]) if "n_clusters" in trace else -1
        draw_arena(ax, scenario, frame, title=f"{title}\nt = {t / 60:.1f} min, "
                                               f"{clusters_label(nc)}".strip())
        return []

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    gif = path.with_suffix(".gif")
    targets = [(gif, PillowWriter(fps=fps))]
    if mp4 and shutil.which("ffmpeg"):
        targets.append((path.with_suffix(".mp4"), FFMpegWriter(fps=fps)))
    for out, writer in targets:
        bar = _frame_bar(len(idx), out.name) if progress else None
        anim.save(out, writer=writer, dpi=dpi,
                  progress_callback=(lambda i, n, bar=bar: bar.update(1)) if bar else None)
        if bar is not None:
            bar.close()
    plt.close(fig)
    return [out for out, _ in targets]


def _frame_bar(total: int, name: str):  # noqa: ANN202 - a tqdm bar
    from tqdm import tqdm

    return tqdm(total=total, unit="frame", desc=name, dynamic_ncols=True)
