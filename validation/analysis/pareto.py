"""The Pareto front of a sweep's points in (measured cost, error), and tuning to a target."""
from __future__ import annotations

import math


def _cost_range(p: dict, x: str) -> tuple:
    """A point's measured cost as ``(low, high)``: its repeated timings' range (``<x>_range``), else the value."""
    lo, hi = p.get(f"{x}_range", (p[x], p[x]))
    return float(lo), float(hi)


def pareto_front(points: list, x: str = "frame_ms", y: str = "p95_rel_error") -> list:
    """Indices of the points no other point dominates in (cost ``x``, error ``y``), sorted by ``x``.

    Costs are measured, so each point's cost is the range of its repeated timings (``<x>_range``; the value
    alone where there is none). Point j dominates point i when it is clearly cheaper (its highest timing
    below i's lowest) and no worse in error, or when its costs overlap i's and its error is lower. Two
    points of equal error whose timings overlap are ties (:func:`ties`): neither dominates the other, so
    timing noise does not decide which of them is on the front."""
    def dominates(j, i):
        lo_i, hi_i = _cost_range(points[i], x)
        lo_j, hi_j = _cost_range(points[j], x)
        yi, yj = points[i][y], points[j][y]
        return (hi_j < lo_i and yj <= yi) or (lo_j <= hi_i and yj < yi)
    front = [i for i in range(len(points)) if not any(dominates(j, i) for j in range(len(points)) if j != i)]
    return sorted(front, key=lambda i: (points[i][x], points[i][y]))


def ties(points: list, i: int, x: str = "frame_ms", y: str = "p95_rel_error") -> list:
    """The other points of the same error as point ``i`` whose measured costs overlap its own."""
    lo, hi = _cost_range(points[i], x)
    return [j for j, p in enumerate(points) if j != i and p[y] == points[i][y]
            and not (_cost_range(p, x)[1] < lo or _cost_range(p, x)[0] > hi)]


def mark_front(points: list) -> None:
    """Each point's ``pareto`` (on the front in (frame_ms, p95_rel_error)) and ``ties`` (indices), in place."""
    front = set(pareto_front(points))
    for i, p in enumerate(points):
        p["pareto"] = i in front
        p["ties"] = ties(points, i)


def metric_of(point: dict, metric: str, cases=None) -> float:
    """A sweep point's ``metric``, over the case indices ``cases`` (None: the point's own, over all cases):
    mean, 95th percentile or largest |relative error| from its ``rel_error``, the largest display difference
    in 8-bit codes from its ``code_diff``."""
    if cases is None:
        return point[metric]
    if metric == "display_code_diff":
        return float(max(point["code_diff"][i] for i in cases))
    from .summary import accuracy
    return accuracy([point["rel_error"][i] for i in cases])[metric]


def tune(data: dict, conditions, limit: float | None = None):
    """The cheapest point (by measured ``frame_ms``) meeting every condition, or None.

    ``conditions``: ``[(metric, limit, case indices or None), ...]``; or a metric name with ``limit``."""
    if isinstance(conditions, str):
        conditions = [(conditions, limit, None)]
    ok = [p for p in data["points"] if all(metric_of(p, m, idx) <= lim for m, lim, idx in conditions)]
    return min(ok, key=lambda p: p["frame_ms"]) if ok else None
