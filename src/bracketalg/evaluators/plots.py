"""Pictures of a shape index (matplotlib, written as PNG): the invariant-space clouds of the
classes (thesis figures 3.3-3.4), the fitted zero sets over the data (figure 3.2) and a
confusion matrix."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from bracketalg.errors import InputError
from bracketalg.evaluators.recognize import class_ellipsoid
from bracketalg.pictures import new_figure, save_png


def _pick(index, classes: Sequence[str] | None, limit: int) -> list[int]:
    if classes is None:
        return list(range(min(limit, len(index.classes))))
    pos = {c: i for i, c in enumerate(index.classes)}
    unknown = [c for c in classes if c not in pos]
    if unknown:
        raise InputError(f"classes not in the index: {unknown}")
    return [pos[c] for c in classes]


def plot_invariant_space(index, path: str | os.PathLike, features: tuple[int, int] = (0, 1),
                         classes: Sequence[str] | None = None, limit: int = 12) -> Path:
    """Scatter of two feature columns, one colour per class (each class a cloud of its shape's
    random affine images), each cloud inside its minimal enclosing ellipse (Khachiyan)."""
    i, j = features
    D = index.features.shape[1]
    if not (0 <= i < D and 0 <= j < D and i != j):
        raise InputError(f"features must be two distinct columns in 0..{D - 1}")
    picked = _pick(index, classes, limit)
    plt, fig = new_figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot()
    cmap = plt.get_cmap("tab20")
    names = index.feature_names
    t = np.linspace(0, 2 * np.pi, 200)
    spread = np.ptp(index.features[:, [i, j]], axis=0).max()
    for n, k in enumerate(picked):
        Z = index.features[index.sample_class == k][:, [i, j]]
        colour = cmap(n % 20)
        ax.scatter(Z[:, 0], Z[:, 1], s=6, color=colour, label=index.classes[k], alpha=0.7)
        # the minimal ellipse of the plotted cloud (Khachiyan), as section 3.4 proposes
        c, A = class_ellipsoid(Z, floor=1e-3 * max(spread, 1e-12))
        w, V = np.linalg.eigh(np.linalg.inv(A))
        ring = c[:, None] + (V * np.sqrt(np.maximum(w, 0))) @ np.stack([np.cos(t), np.sin(t)])
        ax.plot(ring[0], ring[1], color=colour, lw=0.8)
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
    ax.set_title("absolute affine invariants under random affine maps")
    ax.legend(fontsize=7, markerscale=2, loc="best", ncol=2)
    return save_png(plt, fig, path)


def plot_zero_sets(index, path: str | os.PathLike, shapes: Sequence[int] | None = None,
                   limit: int = 12) -> Path:
    """The data of each indexed shape (dots) and the zero set of its fitted polynomial."""
    picked = list(range(min(limit, len(index.points)))) if shapes is None else list(shapes)
    if not picked or not all(0 <= k < len(index.points) for k in picked):
        raise InputError(f"shapes must be indices in 0..{len(index.points) - 1}")
    cols = min(4, len(picked))
    rows = -(-len(picked) // cols)
    plt, fig = new_figure(figsize=(3 * cols, 3 * rows))
    for n, k in enumerate(picked):
        ax = fig.add_subplot(rows, cols, n + 1)
        pts = index.points[k]
        poly = index.base_polynomial(k)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.25 * (hi - lo).max()
        bounds = np.stack([lo - pad, hi + pad], axis=1)
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="0.5")
        for line in poly.zero_set(bounds, resolution=200):
            ax.plot(line[:, 0], line[:, 1], color="C3", lw=1.2)
        ax.set_xlim(*bounds[0])
        ax.set_ylim(*bounds[1])
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(index.classes[int(index.shape_class[k])], fontsize=8)
    fig.suptitle(f"degree-{index.base_polynomial(picked[0]).degree} fits "
                 f"({index.settings.get('method', '')})")
    return save_png(plt, fig, path)


def plot_confusion(matrix, classes: Sequence[str], path: str | os.PathLike,
                   title: str = "confusion matrix") -> Path:
    """Row-normalised confusion matrix (rows: true class, columns: decision)."""
    M = np.asarray(matrix, dtype=float)
    if M.shape != (len(classes), len(classes)):
        raise InputError(f"a confusion matrix of {len(classes)} classes is square, got {M.shape}")
    R = M / np.maximum(M.sum(axis=1, keepdims=True), 1)
    size = min(14, 2 + 0.3 * len(classes))
    plt, fig = new_figure(figsize=(size, size * 0.9))
    ax = fig.add_subplot()
    im = ax.imshow(R, cmap="Blues", vmin=0, vmax=1)
    if len(classes) <= 40:
        ax.set_xticks(range(len(classes)), classes, rotation=90, fontsize=7)
        ax.set_yticks(range(len(classes)), classes, fontsize=7)
    ax.set_xlabel("decision")
    ax.set_ylabel("true class")
    acc = np.trace(M) / max(M.sum(), 1)
    ax.set_title(f"{title} (accuracy {acc:.3f}, {int(M.sum())} queries)")
    fig.colorbar(im, ax=ax, fraction=0.046)
    return save_png(plt, fig, path)


def plot_registration(index, points, decision, path: str | os.PathLike, limit: int = 4) -> Path:
    """The query registered onto each of the (up to ``limit``) best-scored shortlisted shapes
    of a registration-stage ``decision``: model contour (grey) and mapped query (red), with the
    registration distance."""
    from bracketalg.evaluators.recognize import register

    if decision.stage != "registration":
        raise InputError("a registration picture needs a decision of the registration stage")
    best = sorted(decision.scores.items(), key=lambda kv: kv[1])[:limit]
    names = [c for c, _ in best]
    shapes = [k for k, c in enumerate(index.shape_class) if index.classes[int(c)] in names]
    group = index.settings.get("group", "affine")
    regs = sorted(register(points, index.models(group), shapes), key=lambda r: r.distance)
    regs = regs[:limit]
    plt, fig = new_figure(figsize=(3.2 * len(regs), 3.4))
    for n, r in enumerate(regs):
        ax = fig.add_subplot(1, len(regs), n + 1)
        model = index.points[r.model]
        ax.plot(*np.vstack([model, model[:1]]).T, color="0.6", lw=2.5)
        ax.plot(*r.apply(points).T, ".", ms=2, color="C3")
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{index.classes[int(index.shape_class[r.model])]}\n"
                     f"distance {r.distance:.3g}", fontsize=8)
    fig.suptitle(f"query registered onto the best shapes ({group})", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.88))  # keep the panel titles clear of the suptitle
    return save_png(plt, fig, path)


def plot_fit(poly, points: np.ndarray, path: str | os.PathLike, title: str | None = None
             ) -> Path:
    """A fitted 2D implicit polynomial's zero set (red) over its data points (grey), with a
    ``title`` (default: the degree and the number of points) and labelled axes."""
    pts = np.asarray(points, dtype=float)
    if poly.nvars != 2 or pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError("plot_fit draws 2D curves only")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = 0.25 * (hi - lo).max()
    bounds = np.stack([lo - margin, hi + margin], axis=1)
    plt, fig = new_figure(figsize=(5, 5))
    ax = fig.add_subplot()
    ax.plot(pts[:, 0], pts[:, 1], ".", ms=2, color="0.3", label="data")
    for k, curve in enumerate(poly.zero_set(bounds)):
        ax.plot(curve[:, 0], curve[:, 1], "-", color="tab:red", lw=1,
                label=f"degree-{poly.degree} zero set" if k == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(title or f"degree-{poly.degree} implicit fit of {len(pts)} points", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    return save_png(plt, fig, path, dpi=120)


__all__ = [
    "plot_confusion", "plot_fit", "plot_invariant_space", "plot_registration",
    "plot_zero_sets",
]
