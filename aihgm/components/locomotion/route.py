r"""A route for the pelvis around known furniture: the shortest path in a visibility graph.

The robot's map is a set of axis-aligned floor footprints (tables, walls, a closed door), each grown by the
clearance the body needs (the configuration-space obstacles of a disc robot: Lozano-Pérez & Wesley 1979). The
shortest path between two points among such obstacles runs straight or through their corners, so the graph's
nodes are the grown corners (pushed out by a small margin), the start and the goal; an edge joins two nodes whose
segment crosses no grown footprint's interior; Dijkstra's algorithm finds the path. The walker then walks it
waypoint by waypoint. An end that lies inside a grown footprint (standing close to a table, as the robot does to
reach it) is joined to the graph by a straight step to the nearest point outside it (backing away from the table,
or the last step up to it).
"""

from __future__ import annotations

import heapq

import numpy as np

CORNER_MARGIN = 0.05  # m, corners are pushed this far beyond the grown footprint
STEP_MARGIN = 0.3  # m, the least clearance of the straight step out of (or into) the grown footprints at an end


def _crosses(a: np.ndarray, b: np.ndarray, box: tuple[float, float, float, float]) -> bool:
    """Whether the segment a→b passes through the open rectangle ``box`` (Liang–Barsky clipping)."""
    x0, y0, x1, y1 = box
    d = b - a
    t0, t1 = 0.0, 1.0
    for p, q in ((-d[0], a[0] - x0), (d[0], x1 - a[0]), (-d[1], a[1] - y0), (d[1], y1 - a[1])):
        if abs(p) < 1e-12:
            if q <= 0:
                return False
            continue
        t = q / p
        if p < 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return False
    return t1 - t0 > 1e-9


def _inside(p: np.ndarray, box) -> bool:
    return box[0] < p[0] < box[2] and box[1] < p[1] < box[3]


def plan_route(start, goal, footprints, clearance) -> list[np.ndarray]:
    """Waypoints from ``start`` to ``goal`` (the goal last, the start left out) around ``footprints``
    ((x_min, y_min, x_max, y_max) each) grown by ``clearance`` (m: one for all, or one per footprint); ValueError
    when none exists."""
    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    clearances = np.broadcast_to(np.asarray(clearance, float), (len(footprints),))
    if np.any(clearances < 0):
        raise ValueError(f"plan_route: clearances must be >= 0, got {clearance}")
    blocking = [(x0 - c, y0 - c, x1 + c, y1 + c) for (x0, y0, x1, y1), c in zip(footprints, clearances)]
    m = CORNER_MARGIN
    corners = [np.array([x, y]) for x0, y0, x1, y1 in blocking for x in (x0 - m, x1 + m) for y in (y0 - m, y1 + m)]
    m = STEP_MARGIN
    raw = [tuple(map(float, f)) for f in footprints]
    raw += [(x0 - m, y0 - m, x1 + m, y1 + m) for x0, y0, x1, y1 in raw]
    exits, entries = _exits(start, blocking, raw), _exits(goal, blocking, raw)
    nodes = [e for e, _ in exits] + [e for e, _ in entries] + [c for c in corners if not any(_inside(c, b) for b in blocking)]
    n_exit, n_entry = len(exits), len(entries)
    free = lambda a, b: not any(_crosses(a, b, box) for box in blocking)  # noqa: E731
    dist = {i: d for i, (_, d) in enumerate(exits)}
    previous, queue = {}, [(d, i) for i, d in dist.items()]
    heapq.heapify(queue)
    best, best_entry = np.inf, None
    while queue:
        d, i = heapq.heappop(queue)
        if d > dist.get(i, np.inf) or d >= best:
            continue
        if n_exit <= i < n_exit + n_entry and d + entries[i - n_exit][1] < best:
            best, best_entry = d + entries[i - n_exit][1], i
        for j in range(len(nodes)):
            if j != i and free(nodes[i], nodes[j]):
                nd = d + float(np.linalg.norm(nodes[j] - nodes[i]))
                if nd < dist.get(j, np.inf):
                    dist[j], previous[j] = nd, i
                    heapq.heappush(queue, (nd, j))
    if best_entry is None:
        raise ValueError(f"no route from {start.round(2).tolist()} to {goal.round(2).tolist()} around the map")
    path, i = [], best_entry
    while True:
        path.append(nodes[i])
        if i not in previous:
            break
        i = previous[i]
    path = [q for q in path[::-1] if q is not start]
    if not path or path[-1] is not goal:
        path.append(goal)
    return [q for k, q in enumerate(path) if k == 0 or not np.allclose(q, path[k - 1])]


def _exits(p: np.ndarray, boxes, solid, depth: int = 3) -> list[tuple[np.ndarray, float]]:
    """(point, distance from ``p``): ``p`` itself if it is in no box, else the points outside them all reached by
    straight exits from the boxes it is in (one box's exit may fall in another: up to ``depth`` exits), none through
    a ``solid`` footprint (the footprints, and those grown by ``STEP_MARGIN`` that ``p`` is not already in)."""
    if not any(_inside(p, b) for b in boxes):
        return [(p, 0.0)]
    solid = [f for f in solid if not _inside(p, f)]  # (already that close: stepping away is allowed)
    frontier, found = [(p, 0.0)], []
    for _ in range(depth):
        exits = []
        for q, d in frontier:
            for x0, y0, x1, y1 in (b for b in boxes if _inside(q, b)):
                m = CORNER_MARGIN
                for e in (np.array([x0 - m, q[1]]), np.array([x1 + m, q[1]]), np.array([q[0], y0 - m]), np.array([q[0], y1 + m])):
                    if not any(_crosses(p, e, f) for f in solid):  # (the straight step from p itself)
                        exits.append((e, d + float(np.linalg.norm(e - q))))
        found += [(e, d) for e, d in exits if not any(_inside(e, b) for b in boxes)]
        frontier = [(e, d) for e, d in exits if any(_inside(e, b) for b in boxes)]
        if not frontier:
            break
    if not found:
        raise ValueError(f"{np.round(p, 2).tolist()} is enclosed by the map's footprints")
    return found
