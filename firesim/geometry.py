"""Polygon geometry on numpy arrays: area, centroid, containment, distance.

Polygons are (k, 2) arrays of vertices in metres, without the closing repeat.
"""

from __future__ import annotations

import numpy as np


def signed_area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def area(polygon: np.ndarray) -> float:
    return abs(signed_area(polygon))


def counter_clockwise(polygon: np.ndarray) -> np.ndarray:
    return polygon if signed_area(polygon) >= 0 else polygon[::-1].copy()


def centroid(polygon: np.ndarray) -> np.ndarray:
    x, y = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    a = cross.sum() / 2.0
    if abs(a) < 1e-12:
        return polygon.mean(axis=0)
    return np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / (6.0 * a)


def rectangle(center: np.ndarray, size: np.ndarray) -> np.ndarray:
    cx, cy = center
    hw, hh = size[0] / 2.0, size[1] / 2.0
    return np.array([[cx - hw, cy - hh], [cx + hw, cy - hh], [cx + hw, cy + hh], [cx - hw, cy + hh]])


def contains(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Even-odd rule: which of the (n, 2) points lie inside the polygon."""
    x, y = points[:, 0:1], points[:, 1:2]
    ax, ay = polygon[:, 0], polygon[:, 1]
    bx, by = np.roll(ax, -1), np.roll(ay, -1)
    crosses = (ay > y) != (by > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = ax + (y - ay) * (bx - ax) / (by - ay)
    return (np.count_nonzero(crosses & (x < x_at), axis=1) % 2) == 1


def boundary_distance(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance from each of the (n, 2) points to the polygon's boundary."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    length2 = np.maximum((ab**2).sum(axis=1), 1e-12)
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab[None]).sum(axis=2) / length2, 0.0, 1.0)
    closest = a[None] + t[..., None] * ab[None]
    return np.sqrt(((points[:, None, :] - closest) ** 2).sum(axis=2)).min(axis=1)


def is_convex(polygon: np.ndarray) -> bool:
    edges = np.roll(polygon, -1, axis=0) - polygon
    cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    return bool((cross >= -1e-9).all() or (cross <= 1e-9).all())
