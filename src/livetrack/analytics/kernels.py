"""The analytics steps' per-frame state updates as loops for numba (``backend="numba"``).

One job: the per-frame arithmetic of the zone, line, stationary, speed and heatmap steps
written as plain loops over tracks (and zones, lines, edges) for numba.  With 20 tracks,
10 zones and 10 lines, the vectorised numpy path of each step (kept in its module, and
run by the tests on the same input as these kernels) spends its time in a few dozen numpy
call overheads of about a microsecond each; one compiled call per step replaces them
(``benchmarks/bench_analytics.py``).  Event emission stays in Python, in the steps, and
runs only for the events that fire.

Each kernel works in place on the step's working-set arrays (row-aligned with the
reported tracks, :mod:`livetrack.analytics._slots`) and returns the number of rows or
cells that need Python this frame.  The kernels are plain functions here, jitted on the
first call of :func:`numba_kernels` (and cached on disk by numba), so importing this
module never needs numba.  The point-in-polygon test is the crossing number of
:class:`livetrack.analytics.geometry.PolygonSet` (points within 1e-6 pixel of an edge
inside), on the edge table of :func:`edge_table`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

__all__ = ["EDGE_TOL", "Kernels", "edge_table", "numba_kernels", "resolve_backend"]

#: pixels: a point this close to a polygon edge is on it (as in :mod:`.geometry`)
EDGE_TOL = 1e-6


def edge_table(polygons: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The edges of several polygons for :func:`in_polygon`.

    Returns
    -------
    edges : np.ndarray
        ``(E, 11)`` float64 rows ``ax, ay, ex, ey, sx, sy, ylo, yhi, tol, lo, hi``: start
        point, edge vector, edge vector signed to point down, y range, and the on-edge
        bounds of the cross product and of the projection (both scaled by the length).
    starts : np.ndarray
        ``(Z + 1,)`` int64: polygon z has edges ``starts[z]:starts[z + 1]``.
    """
    rows, starts = [], [0]
    for p in polygons:
        p = np.asarray(p, np.float64).reshape(-1, 2)
        a, b = p, np.roll(p, -1, axis=0)
        e = b - a
        down = np.where(e[:, 1] < 0, -1.0, 1.0)
        length = np.hypot(e[:, 0], e[:, 1])
        rows.append(
            np.stack(
                [
                    a[:, 0],
                    a[:, 1],
                    e[:, 0],
                    e[:, 1],
                    e[:, 0] * down,
                    e[:, 1] * down,
                    np.minimum(a[:, 1], b[:, 1]),
                    np.maximum(a[:, 1], b[:, 1]),
                    EDGE_TOL * length,
                    -EDGE_TOL * length,
                    length * length + EDGE_TOL * length,
                ],
                axis=1,
            )
        )
        starts.append(starts[-1] + len(p))
    edges = np.concatenate(rows) if rows else np.zeros((0, 11))
    return np.ascontiguousarray(edges), np.array(starts, np.int64)


# ------------------------------------------------------------------ kernels
def in_polygon(px, py, edges, first, last):  # pragma: no cover - run compiled
    """Point ``(px, py)`` inside (or on) the polygon of edges ``first:last``."""
    inside = False
    for k in range(first, last):
        rx = px - edges[k, 0]
        ry = py - edges[k, 1]
        cross = edges[k, 4] * ry - edges[k, 5] * rx
        if abs(cross) <= edges[k, 8]:
            dot = edges[k, 2] * rx + edges[k, 3] * ry
            if edges[k, 9] <= dot <= edges[k, 10]:
                return True
        if edges[k, 6] <= py < edges[k, 7] and cross > 0:
            inside = not inside
    return inside


def zone_update(
    x,
    amat,
    req,
    edges,
    starts,
    use_filter,
    class_ok,
    area_lo,
    area_hi,
    score_lo,
    score,
    inside,
    pending,
    change_t,
    thr_in,
    thr_out,
    loiter_at,
    t,
    toggled,
):  # pragma: no cover - run compiled
    """Zones: pending runs against the state, their start times, and the toggles.

    Returns the number of (track, zone) cells that toggle or start loitering this frame.
    """
    n = x.shape[0]
    nz = starts.shape[0] - 1
    nu = amat.shape[1] // 2
    pts = np.empty((nu, 2))
    fire = 0
    for i in range(n):
        for u in range(nu):
            px = 0.0
            py = 0.0
            for c in range(4):
                px += x[i, c] * amat[c, 2 * u]
                py += x[i, c] * amat[c, 2 * u + 1]
            pts[u, 0] = px
            pts[u, 1] = py
        area = (float(x[i, 2]) - x[i, 0]) * (float(x[i, 3]) - x[i, 1])
        for z in range(nz):
            hit = True
            for u in range(nu):
                if req[u, z] and not in_polygon(
                    pts[u, 0], pts[u, 1], edges, starts[z], starts[z + 1]
                ):
                    hit = False
                    break
            was = inside[i, z]
            if use_filter and hit and not was:  # the filters gate entry only
                hit = (
                    class_ok[i, z] and area_lo[z] <= area <= area_hi[z] and score[i] >= score_lo[z]
                )
            p = pending[i, z] + 1 if hit != was else 0
            pending[i, z] = p
            if p == 1:
                change_t[i, z] = t
            tg = p >= (thr_out[z] if was else thr_in[z])
            toggled[i, z] = tg
            if tg or loiter_at[i, z] <= t:
                fire += 1
    return fire


def cuts_segment(p1x, p1y, p2x, p2y, ax, ay, bx, by):  # pragma: no cover - run compiled
    """The path p1 -> p2 meets the segment a -> b (as :func:`.geometry.segment_intersection`)."""
    rx, ry = p2x - p1x, p2y - p1y
    sx, sy = bx - ax, by - ay
    qx, qy = ax - p1x, ay - p1y
    denom = rx * sy - ry * sx
    if denom == 0.0:
        return False
    t = (qx * ry - qy * rx) / denom
    u = (qx * sy - qy * sx) / denom
    return 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0


def line_update(
    x,
    side_map,
    side_c,
    req,
    ref_map,
    ref_of,
    min_frames,
    ends,
    conf,
    run,
    run_side,
    was_on,
    last_old,
    run_start,
    prev,
    pending,
    side_out,
    crossed,
):  # pragma: no cover - run compiled
    """Lines: sides, runs off the settled side, frozen positions and crossings.

    ``crossed[i, l]``: track i completed a run on a new side of line l after settling, and
    its path from the last position on the old side to the first on the new one cuts the
    segment ``ends[l]``.  Returns the number of crossed cells.
    """
    n = x.shape[0]
    nl = conf.shape[1]
    nu = side_map.shape[1] // nl
    nr = ref_map.shape[1] // 2
    cur = np.empty((nr, 2))
    count = 0
    for i in range(n):
        for r in range(nr):
            px = 0.0
            py = 0.0
            for c in range(4):
                px += x[i, c] * ref_map[c, 2 * r]
                py += x[i, c] * ref_map[c, 2 * r + 1]
            cur[r, 0] = px
            cur[r, 1] = py
        all_on = True
        for ln in range(nl):
            above = True
            below = True
            for u in range(nu):
                col = u * nl + ln
                v = 0.0
                for c in range(4):
                    v += x[i, c] * side_map[c, col]
                v -= side_c[col]
                if nu == 1:
                    above = v > 0
                    below = v < 0
                elif req[u, ln]:
                    above = above and v > 0
                    below = below and v < 0
            s = 1.0 if above else (-1.0 if below else 0.0)
            side_out[i, ln] = s
            seen = s != 0.0
            cf = conf[i, ln]
            on = seen and s == cf
            off = seen and not on
            same = s == run_side[i, ln]
            if off:
                run[i, ln] = run[i, ln] + 1.0 if same else 1.0
                run_side[i, ln] = s
                if not same:
                    run_start[i, ln, 0] = cur[ref_of[ln], 0]
                    run_start[i, ln, 1] = cur[ref_of[ln], 1]
            elif on:
                run[i, ln] = 0.0
                run_side[i, ln] = 0.0
            if was_on[i, ln] and not on:  # the last position on the settled side
                last_old[i, ln, 0] = prev[i, ref_of[ln], 0]
                last_old[i, ln, 1] = prev[i, ref_of[ln], 1]
            settle = off and run[i, ln] >= min_frames[ln]
            cr = (
                settle
                and cf != 0.0
                and cuts_segment(
                    last_old[i, ln, 0],
                    last_old[i, ln, 1],
                    run_start[i, ln, 0],
                    run_start[i, ln, 1],
                    ends[ln, 0, 0],
                    ends[ln, 0, 1],
                    ends[ln, 1, 0],
                    ends[ln, 1, 1],
                )
            )
            crossed[i, ln] = cr
            if cr:
                count += 1
            if settle:
                cf = s
                conf[i, ln] = s
            now_on = seen and s == cf
            was_on[i, ln] = now_on
            if not now_on:
                all_on = False
        pending[i] = not all_on
        for r in range(nr):
            prev[i, r, 0] = cur[r, 0]
            prev[i, r, 1] = cur[r, 1]
    return count


def still_update(
    x,
    ref,
    tol,
    rtol,
    since,
    start_at,
    last_seen,
    still,
    t,
    max_gap,
    tolerance,
    min_px,
    ratio,
    seconds,
    ended,
    gap,
    end_since,
    end_last,
    started,
):  # pragma: no cover - run compiled
    """Stationary: still periods, hysteresis, gaps; ends and starts.

    Returns ``ended count * 65536 + started count`` (rows that need events).
    """
    n = x.shape[0]
    n_end = 0
    n_start = 0
    for i in range(n):
        st = still[i]
        beyond = False
        for c in range(4):
            lim = rtol[i, c] if st else tol[i, c]
            if abs(x[i, c] - ref[i, c]) > lim:
                beyond = True
        g = t - last_seen[i] > max_gap
        ended[i] = False
        started[i] = False
        gap[i] = g
        if beyond or g:
            if st:
                ended[i] = True
                end_since[i] = since[i]
                end_last[i] = last_seen[i]
                n_end += 1
                still[i] = False
            tw = max(tolerance * (float(x[i, 2]) - x[i, 0]), min_px)
            th = max(tolerance * (float(x[i, 3]) - x[i, 1]), min_px)
            for c in range(4):
                ref[i, c] = x[i, c]
                tol[i, c] = tw if c % 2 == 0 else th
                rtol[i, c] = tol[i, c] * ratio
            since[i] = t
            start_at[i] = t + seconds
        last_seen[i] = t
        if start_at[i] <= t:
            start_at[i] = math.inf
            still[i] = True
            started[i] = True
            n_start += 1
    return n_end * 65536 + n_start


def ring_advance(ring, sums, drop, head):  # pragma: no cover - run compiled
    """Speed window: subtract the frames ``drop`` from every slot's sums; clear frame ``head``."""
    for s in range(ring.shape[0]):
        for d in drop:
            for a in range(2):
                for b in range(4):
                    sums[s, a, b] -= ring[s, d, a, b]
        for a in range(2):
            for b in range(4):
                ring[s, head, a, b] = 0.0


def speed_update(
    x,
    to_plane,
    plane_off,
    quad,
    slots,
    ring,
    sums,
    head,
    t_rel,
    first_t,
    oldest,
    t,
    min_span,
    max_kmh,
    heading_min,
    ssum,
    scount,
    smax,
    ok,
    kmh,
    heading,
    has_heading,
    mean,
):  # pragma: no cover - run compiled
    """Speed: ground points in the plane, window sums, least-squares velocity, statistics.

    Returns the number of tracks with a speed this frame.
    """
    n = x.shape[0]
    count = 0
    for i in range(n):
        gx = 0.5 * (float(x[i, 0]) + x[i, 2])
        gy = x[i, 3]
        covered = in_polygon(gx, gy, quad, 0, quad.shape[0])
        q0 = plane_off[0]
        q1 = plane_off[1]
        q2 = plane_off[2]
        for c in range(4):
            q0 += x[i, c] * to_plane[c, 0]
            q1 += x[i, c] * to_plane[c, 1]
            q2 += x[i, c] * to_plane[c, 2]
        s = slots[i]
        if covered:
            p0, p1, p2, p3 = 1.0, t_rel, q0 / q2, q1 / q2
        else:
            p0, p1, p2, p3 = 0.0, 0.0, 0.0, 0.0
        ring[s, head, 0, 0] = p0 * p0
        ring[s, head, 0, 1] = p0 * p1
        ring[s, head, 0, 2] = p0 * p2
        ring[s, head, 0, 3] = p0 * p3
        ring[s, head, 1, 0] = p1 * p0
        ring[s, head, 1, 1] = p1 * p1
        ring[s, head, 1, 2] = p1 * p2
        ring[s, head, 1, 3] = p1 * p3
        for a in range(2):
            for b in range(4):
                sums[s, a, b] += ring[s, head, a, b]
        cnt = sums[s, 0, 0]
        st = sums[s, 0, 1]
        den = cnt * sums[s, 1, 1] - st * st
        first = min(first_t[i], t) if covered else math.inf
        first_t[i] = first
        good = (t - max(first, oldest) >= min_span - 1e-9) and den > 1e-12
        ok[i] = good
        if good:
            vx = (cnt * sums[s, 1, 2] - st * sums[s, 0, 2]) / den
            vy = (cnt * sums[s, 1, 3] - st * sums[s, 0, 3]) / den
            v = min(3.6 * math.hypot(vx, vy), max_kmh)
            kmh[i] = v
            heading[i] = (np.rint(math.degrees(math.atan2(vy, vx)) * 1e6) / 1e6) % 360.0
            has_heading[i] = v >= heading_min
            ssum[i] += v
            scount[i] += 1
            smax[i] = max(smax[i], v)
            count += 1
        else:
            kmh[i] = 0.0
            heading[i] = 0.0
            has_heading[i] = False
        mean[i] = ssum[i] / scount[i] if scount[i] else math.nan
    return count


def heat_update(
    x, point, sx, sy, ncols, nrows, bucket, slots, visited, heat, track_bucket, new_bucket
):  # pragma: no cover - run compiled
    """Heatmap: one visit per track, grid cell and time bucket; the tracks new in the bucket.

    ``visited[slot, cell]`` is the last bucket in which the track counted in the cell;
    ``heat`` is the flat grid.  Returns the number of tracks seen for the first time in
    this bucket (``new_bucket``).
    """
    n = x.shape[0]
    count = 0
    for i in range(n):
        px = 0.0
        py = 0.0
        for c in range(4):
            px += x[i, c] * point[c, 0]
            py += x[i, c] * point[c, 1]
        col = math.floor(px * sx)
        row = math.floor(py * sy)
        if 0 <= col < ncols and 0 <= row < nrows:
            cell = row * ncols + col
            if visited[slots[i], cell] != bucket:
                visited[slots[i], cell] = bucket
                heat[cell] += 1
        nb = track_bucket[i] != bucket
        new_bucket[i] = nb
        if nb:
            track_bucket[i] = bucket
            count += 1
    return count


def zone_apply(
    toggled,
    inside,
    pending,
    change_t,
    enter_t,
    loiter_at,
    thr,
    loitering,
    ever,
    t,
    enter,
    leave,
    loit,
    was_inside,
    was_loit,
    was_ever,
    enter_before,
):  # pragma: no cover - run compiled
    """Zones, on a frame with toggles or loitering: apply them; the masks for the events."""
    n, nz = inside.shape
    for i in range(n):
        for z in range(nz):
            w = inside[i, z]
            tg = toggled[i, z]
            was_inside[i, z] = w
            was_loit[i, z] = loitering[i, z]
            was_ever[i, z] = ever[i, z]
            enter_before[i, z] = enter_t[i, z]
            en = tg and not w
            lv = tg and w
            enter[i, z] = en
            leave[i, z] = lv
            if tg:
                pending[i, z] = 0
            if en:
                enter_t[i, z] = change_t[i, z]
                loiter_at[i, z] = change_t[i, z] + thr[i, z]
                ever[i, z] = True
            if lv:
                loiter_at[i, z] = math.inf
            now = w != tg
            lo = now and loiter_at[i, z] <= t
            if lo:
                loiter_at[i, z] = math.inf
            loit[i, z] = lo
            loitering[i, z] = (loitering[i, z] or lo) and now
            inside[i, z] = now


def zones_inside(x, amat, req, edges, starts, out):  # pragma: no cover - run compiled
    """``out[i, z]``: every anchor point of box i that zone z requires is inside polygon z."""
    n = x.shape[0]
    nz = starts.shape[0] - 1
    nu = amat.shape[1] // 2
    for i in range(n):
        for z in range(nz):
            hit = True
            for u in range(nu):
                if not req[u, z]:
                    continue
                px = 0.0
                py = 0.0
                for c in range(4):
                    px += x[i, c] * amat[c, 2 * u]
                    py += x[i, c] * amat[c, 2 * u + 1]
                if not in_polygon(px, py, edges, starts[z], starts[z + 1]):
                    hit = False
                    break
            out[i, z] = hit


def speeding_update(
    inside, ok, kmh, heading, has_heading, limit, release, active, top, last, start, stop
):  # pragma: no cover - run compiled
    """Speeding: starts over the limit in the zone; ends (1 left the zone, 2 no speed, 3 slowed).

    Returns the number of (track, limit) cells that start or end.
    """
    n, nl = inside.shape
    count = 0
    for i in range(n):
        last[i, 0] = kmh[i] if ok[i] else math.nan
        last[i, 1] = heading[i] if has_heading[i] else math.nan
        for k in range(nl):
            begins = False
            ends = 0
            if active[i, k]:
                if ok[i]:
                    top[i, k] = max(top[i, k], kmh[i])
                if not inside[i, k]:
                    ends = 1
                elif not ok[i]:
                    ends = 2
                elif kmh[i] < limit[k] - release:
                    ends = 3
            else:
                begins = inside[i, k] and ok[i] and kmh[i] > limit[k]
            start[i, k] = begins
            stop[i, k] = ends
            if begins or ends:
                count += 1
    return count


def speed_frame(
    x,
    to_plane,
    plane_off,
    quad,
    slots,
    ring,
    sums,
    drop,
    head,
    fp,
    first_t,
    ssum,
    scount,
    smax,
    ok,
    kmh,
    heading,
    has_heading,
    mean,
    amat,
    req,
    edges,
    starts,
    own,
    inside,
    limit,
    active,
    top,
    last,
    start,
    stop,
):  # pragma: no cover - run compiled
    """One frame of the speed step: the window, the speeds and the speeding state.

    ``fp`` holds ``t, t - origin, oldest frame time, min_span, max_kmh, heading_min,
    release_kmh``; ``inside[:, own[j]]`` is computed here for the zone limits given by their
    polygon (edges ``starts[j]:starts[j + 1]``), the other columns come filled.  Returns the
    number of (track, limit) cells that start or end speeding.
    """
    ring_advance(ring, sums, drop, head)
    speed_update(
        x,
        to_plane,
        plane_off,
        quad,
        slots,
        ring,
        sums,
        head,
        fp[1],
        first_t,
        fp[2],
        fp[0],
        fp[3],
        fp[4],
        fp[5],
        ssum,
        scount,
        smax,
        ok,
        kmh,
        heading,
        has_heading,
        mean,
    )
    if limit.shape[0] == 0:
        return 0
    if own.shape[0]:
        mine = np.empty((x.shape[0], own.shape[0]), np.bool_)
        zones_inside(x, amat, req, edges, starts, mine)
        for i in range(x.shape[0]):
            for j in range(own.shape[0]):
                inside[i, own[j]] = mine[i, j]
    return speeding_update(
        inside, ok, kmh, heading, has_heading, limit, fp[6], active, top, last, start, stop
    )


class Kernels(NamedTuple):
    """The compiled kernels."""

    zone_update: object
    line_update: object
    still_update: object
    speed_update: object
    heat_update: object
    zones_inside: object
    speeding_update: object
    zone_apply: object
    ring_advance: object
    speed_frame: object


_KERNELS: Kernels | tuple | None = None


def numba_kernels() -> Kernels | None:
    """The jitted kernels, compiled (or loaded from numba's cache) on first call; None without
    numba."""
    global _KERNELS
    if _KERNELS is None:
        try:
            import numba
        except ImportError:
            _KERNELS = ()
        else:
            jit = numba.njit(cache=True, nogil=True)
            for helper in (in_polygon, cuts_segment):  # the kernels call the compiled helpers
                globals()[helper.__name__] = jit(helper)
            base = [
                jit(f)
                for f in (
                    zone_update,
                    line_update,
                    still_update,
                    speed_update,
                    heat_update,
                    zones_inside,
                    speeding_update,
                    zone_apply,
                    ring_advance,
                )
            ]
            for f in base:  # speed_frame calls four of them
                globals()[f.py_func.__name__] = f
            _KERNELS = Kernels(*base, jit(speed_frame))
    return _KERNELS or None


def resolve_backend(backend: str, owner: str) -> Kernels | None:
    """The kernels for ``backend`` (``"auto"``, ``"numpy"`` or ``"numba"``), or None for numpy.

    Raises
    ------
    ConfigError
        On an unknown backend, or ``"numba"`` without numba installed.
    """
    from livetrack.errors import ConfigError

    if backend not in ("auto", "numpy", "numba"):
        raise ConfigError(f"{owner}: backend={backend!r} must be 'auto', 'numpy' or 'numba'")
    if backend == "numpy":
        return None
    kernels = numba_kernels()
    if kernels is None and backend == "numba":
        raise ConfigError(f"{owner}: backend='numba' needs numba: pip install numba")
    return kernels
