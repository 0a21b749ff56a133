"""Pictures of a scan analysis (matplotlib, PNG): the segmented range image (one colour per
plane, inner edges drawn on it, convex solid / concave dashed) beside a 3D wireframe of the
objects (edges coloured by object, vertices as dots)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from bracketalg.pictures import new_figure, save_png
from bracketalg.scan.model import RangeScan, ScanScene
from bracketalg.scan.objects import pixel_of

__all__ = ["plot_scene"]


def plot_scene(scan: RangeScan, scene: ScanScene, path: str | os.PathLike) -> Path:
    """Write the segmented range image and the 3D wireframe side by side to ``path``."""
    plt, fig = new_figure(figsize=(13, 5.5))
    ax = fig.add_subplot(1, 2, 1)
    cmap = plt.get_cmap("tab20")
    img = np.ones(scene.labels.shape + (3,))
    if scan.organised:
        dark = scan.valid & (scene.labels < 0)
        img[dark] = 0.6
        for k in range(len(scene.planes)):
            img[scene.labels == k] = cmap(k % 20)[:3]
        # as the sensor sees it: elevation up, azimuth (counter-clockwise) to the left
        ax.imshow(img[::-1, ::-1], interpolation="nearest", aspect="auto")
        h, w = scene.labels.shape
        for e in scene.edges:
            ends = [pixel_of(scan, x) for x in e.endpoints]
            if None not in ends:
                (r0, c0), (r1, c1) = ends
                ax.plot([w - 1 - c0, w - 1 - c1], [h - 1 - r0, h - 1 - r1],
                        "k-" if e.convex else "k--", lw=1.5)
        for p in scene.planes:
            rr, cc = np.nonzero(scene.labels == p.label)
            ax.text(w - 1 - cc.mean(), h - 1 - rr.mean(), p.name, fontsize=7, ha="center")
        ax.set_title("segmented range image (rows: elevation, columns: azimuth)")
    else:
        ax.text(0.5, 0.5, "unorganised cloud: no range image", ha="center")
    ax.set_axis_off()
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    colour = {}
    for k, o in enumerate(scene.objects):
        for name in o.edges:
            colour[name] = cmap((2 * k) % 20)
    for e in scene.edges:
        a, b = e.endpoints
        ax3.plot(*zip(a, b), color=colour.get(e.name, "grey"), ls="-" if e.convex else "--")
    if scene.vertices:
        v = np.array([x.point for x in scene.vertices])
        ax3.scatter(v[:, 0], v[:, 1], v[:, 2], color="black", s=8)
    ax3.scatter([0], [0], [0], marker="^", color="red", s=30)
    if scene.edges:
        ends = np.array([x for e in scene.edges for x in e.endpoints] + [[0.0, 0.0, 0.0]])
        ax3.set_box_aspect(np.maximum(np.ptp(ends, axis=0), 1e-3))
    ax3.set_xlabel("x (m)")
    ax3.set_ylabel("y (m)")
    ax3.set_zlabel("z (m)")
    ax3.set_title("objects: inner edges and vertices (sensor: red)")
    return save_png(plt, fig, path)
