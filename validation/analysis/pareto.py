"""The Pareto front of a sweep's points in (measured cost, error), and tuning to a target."""
from __future__ import annotations

import math


def pareto_front(points: list, x: str = "frame_ms", y: str = "p95_rel_error") -> list:
    """Indices of the points not dominated in (x, y), sorted by x."""
    order = sorted(range(len(points)), key=lambda i: (points[i][x], points[i][y]))
    front, best = [], math.inf
    for i in order:
        if points[i][y] < best:
            front.append(i)
            best = points[i][y]
    return front


def tune(data: dict, metric: str, limit: float):
    """The cheapest point (by measured ``frame_ms``) with ``metric <= limit``, or None."""
    ok = [p for p in data["points"] if p[metric] <= limit]
    return min(ok, key=lambda p: p["frame_ms"]) if ok else None
