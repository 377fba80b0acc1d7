"""Scripted synthetic scenes whose analytics ground truth is known exactly.

One job: describe a scene as a list of actors moving along piecewise-linear
paths of their *ground point* (the bottom centre of the object, where it
touches the ground), in image pixels or in metres on a ground plane seen
through a known homography, and answer from those paths — not from any tracker
— which actor crosses which line in which direction at which frame, enters and
leaves which zone, stands still, leaves an object behind, and how fast it
moves in km/h.  :class:`livetrack.synth.SyntheticScene` renders them when its
``scenario`` option names one (``synth:scenario=street``); the rendering
(texture, shadows, noise, jitter) is the generator's own.

The ``street`` scenario is the built-in demo and the analytics test bed: a
road seen obliquely (a homography from metres to pixels; the four corners of
the calibrated area are :attr:`Scenario.calibration`), two cars at known
speeds in two lanes, people who cross a line, one who waits in a zone, one who
leaves a bag behind.  Objects keep their size in pixels whatever their depth
(the ground points, which the analytics read, follow the perspective exactly).

The truth helpers are deliberately independent of :mod:`livetrack.analytics`:
OpenCV's ``pointPolygonTest`` and plain segment algebra on the exact paths.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from livetrack.errors import ConfigError

__all__ = [
    "SCENARIOS", "Actor", "Crossing", "Scenario", "Visit", "get_scenario", "line_crossings",
    "zone_visits",
]

Point = tuple[float, float]


@dataclass(frozen=True)
class Actor:
    """One scripted object.

    Attributes
    ----------
    name : str
        Unique name (``"car_a"``).
    kind : str
        ``"car"``, ``"person"`` or ``"bag"`` (its class in the truth).
    keys : tuple of (frame, x, y)
        Keyframes of the ground point, linear in between; in metres on the
        ground plane when ``world`` else in image pixels.  The actor is present
        from the first to the last keyframe.
    a, b : float
        Horizontal and vertical semi-axes in pixels.
    shape : str
        ``"ellipse"`` or ``"roundrect"``.
    color : tuple of int
        BGR colour.
    world : bool
        ``keys`` are ground-plane metres.
    owner : str or None
        For an object left behind: the actor that carried it there.
    """

    name: str
    kind: str
    keys: tuple[tuple[float, float, float], ...]
    a: float
    b: float
    shape: str = "ellipse"
    color: tuple[int, int, int] = (30, 215, 235)
    world: bool = False
    owner: str | None = None


@dataclass(frozen=True)
class Crossing:
    """An actor's ground point crossing a directed segment A->B."""

    actor: int
    frame: int
    direction: str  # "a_to_b" (from the left of A->B to its right, y down) or "b_to_a"


@dataclass(frozen=True)
class Visit:
    """An actor's ground point inside a polygon from ``enter`` to ``exit`` (None: still in)."""

    actor: int
    enter: int
    exit: int | None


@dataclass(frozen=True)
class Scenario:
    """A scripted scene: size, length, ground-plane homography and actors.

    Attributes
    ----------
    name : str
        Its name in ``synth:scenario=NAME``.
    width, height, n_frames : int
        Frame size and a length that shows every actor.
    fps : float
        Frame rate of the script.
    image_points, world_points : tuple of 4 points
        Four ground points in pixels and the same points in metres: they define
        the homography and the calibrated area.
    actors : tuple of Actor
        Ids are positions in this tuple.
    zones, lines : dict
        Suggested analytics geometry in pixels (the example deployment file).
    """

    name: str
    width: int
    height: int
    n_frames: int
    fps: float
    image_points: tuple[Point, Point, Point, Point]
    world_points: tuple[Point, Point, Point, Point]
    actors: tuple[Actor, ...]
    zones: dict[str, tuple[Point, ...]] = field(default_factory=dict)
    lines: dict[str, tuple[Point, Point]] = field(default_factory=dict)

    @property
    def homography(self) -> np.ndarray:
        """3x3 float64 world (metres) -> image (pixels)."""
        return cv2.getPerspectiveTransform(np.float32(self.world_points),
                                           np.float32(self.image_points)).astype(np.float64)

    def to_image(self, xy: np.ndarray) -> np.ndarray:
        """Ground points ``(N, 2)`` in metres -> pixels."""
        pts = np.asarray(xy, np.float64).reshape(-1, 1, 2)
        return cv2.perspectiveTransform(pts, self.homography).reshape(-1, 2)

    def ground_path(self, actor: int, n_frames: int) -> np.ndarray:
        """``(n_frames, 2)`` image ground point of ``actor`` per frame (NaN when absent)."""
        spec = self.actors[actor]
        keys = np.asarray(spec.keys, np.float64)
        t = np.arange(n_frames, dtype=np.float64)
        out = np.full((n_frames, 2), np.nan)
        on = (t >= keys[0, 0]) & (t <= keys[-1, 0])
        if len(keys) == 1:
            on = t == keys[0, 0]
        pts = np.stack([np.interp(t[on], keys[:, 0], keys[:, 1]),
                        np.interp(t[on], keys[:, 0], keys[:, 2])], axis=1)
        out[on] = self.to_image(pts) if spec.world else pts
        return out

    def world_path(self, actor: int, n_frames: int) -> np.ndarray:
        """``(n_frames, 2)`` ground point in metres (NaN when absent or not a world actor)."""
        spec = self.actors[actor]
        out = np.full((n_frames, 2), np.nan)
        if not spec.world:
            return out
        keys = np.asarray(spec.keys, np.float64)
        t = np.arange(n_frames, dtype=np.float64)
        on = (t >= keys[0, 0]) & (t <= keys[-1, 0])
        out[on] = np.stack([np.interp(t[on], keys[:, 0], keys[:, 1]),
                            np.interp(t[on], keys[:, 0], keys[:, 2])], axis=1)
        return out

    def speed_kmh(self, actor: int, frame: int) -> float | None:
        """Exact ground speed of a world actor at ``frame`` (None when absent / not world)."""
        spec = self.actors[actor]
        if not spec.world:
            return None
        keys = np.asarray(spec.keys, np.float64)
        for (f0, x0, y0), (f1, x1, y1) in zip(keys[:-1], keys[1:], strict=True):
            if f0 <= frame < f1:
                return float(math.hypot(x1 - x0, y1 - y0) / (f1 - f0) * self.fps * 3.6)
        return None

    def still(self, actor: int) -> list[tuple[int, int]]:
        """Frame ranges ``[first, last]`` over which the actor does not move."""
        keys = self.actors[actor].keys
        return [(int(math.ceil(f0)), int(math.floor(f1)))
                for (f0, x0, y0), (f1, x1, y1) in zip(keys[:-1], keys[1:], strict=True)
                if (x0, y0) == (x1, y1) and f1 > f0]

    def removed(self, n_frames: int | None = None) -> list[tuple[int, int]]:
        """``(object, frame)`` for every still object present from frame 0 that later vanishes."""
        n = self.n_frames if n_frames is None else n_frames
        out = []
        for i, a in enumerate(self.actors):
            first, last = a.keys[0][0], a.keys[-1][0]
            if first == 0 and last < n - 1 and len({(k[1], k[2]) for k in a.keys}) == 1:
                out.append((i, int(math.floor(last)) + 1))
        return out

    def left_behind(self) -> list[tuple[int, int, int]]:
        """``(object, owner, frame)`` for every object left behind by an owner."""
        names = {a.name: i for i, a in enumerate(self.actors)}
        return [(i, names[a.owner], int(math.ceil(a.keys[0][0])))
                for i, a in enumerate(self.actors) if a.owner is not None]


def _in_view(p: np.ndarray, width: int, height: int) -> np.ndarray:
    return np.isfinite(p).all(1) & (p[:, 0] >= 0) & (p[:, 0] < width) & (p[:, 1] >= 0) & (
        p[:, 1] < height)


def line_crossings(scenario: Scenario, a: Point, b: Point, n_frames: int | None = None,
                   ) -> list[Crossing]:
    """Every crossing of segment ``a -> b`` by an actor's ground point, from the exact paths.

    The crossing frame is the first frame on the new side; a crossing counts when
    the step between the two frames cuts the segment itself.  ``a_to_b`` goes
    from the left of ``a -> b`` to its right (image coordinates, y down), i.e.
    from negative to positive ``cross(b - a, p - a)``.
    """
    n = scenario.n_frames if n_frames is None else n_frames
    A, B = np.float64(a), np.float64(b)
    d = B - A
    out = []
    for k in range(len(scenario.actors)):
        p = scenario.ground_path(k, n)
        seen = _in_view(p, scenario.width, scenario.height)
        side = np.sign(d[0] * (p[:, 1] - A[1]) - d[1] * (p[:, 0] - A[0]))
        for f in range(1, n):
            if not (seen[f] and seen[f - 1]) or side[f] == 0 or side[f] == side[f - 1]:
                continue
            prev = f - 1
            while prev > 0 and side[prev] == 0 and seen[prev - 1]:
                prev -= 1
            if side[prev] == 0:
                continue
            p0, p1 = p[prev], p[f]
            r = p1 - p0
            den = r[0] * d[1] - r[1] * d[0]
            if den == 0:
                continue
            s = ((A[0] - p0[0]) * d[1] - (A[1] - p0[1]) * d[0]) / den  # along the step
            u = ((A[0] - p0[0]) * r[1] - (A[1] - p0[1]) * r[0]) / den  # along the segment
            if 0.0 <= s <= 1.0 and 0.0 <= u <= 1.0:
                out.append(Crossing(k, f, "a_to_b" if side[f] > 0 else "b_to_a"))
    return sorted(out, key=lambda c: (c.frame, c.actor))


def zone_visits(scenario: Scenario, polygon: Sequence[Point], n_frames: int | None = None,
                ) -> list[Visit]:
    """Every stay of an actor's ground point inside ``polygon`` (edges count inside)."""
    n = scenario.n_frames if n_frames is None else n_frames
    poly = np.float32(polygon).reshape(-1, 1, 2)
    out = []
    for k in range(len(scenario.actors)):
        p = scenario.ground_path(k, n)
        inside = np.array([bool(np.isfinite(q).all()) and
                           cv2.pointPolygonTest(poly, (float(q[0]), float(q[1])), False) >= 0
                           for q in p])
        f = 0
        while f < n:
            if inside[f]:
                g = f
                while g + 1 < n and inside[g + 1]:
                    g += 1
                out.append(Visit(k, f, g + 1 if g + 1 < n else None))
                f = g + 1
            else:
                f += 1
    return sorted(out, key=lambda v: (v.enter, v.actor))


# --------------------------------------------------------------------------- the street


def _street() -> Scenario:
    """A road seen obliquely: two cars, three walkers, one waits, one leaves a bag.

    The actors are timed so that no two of them touch in the image (a merged
    motion blob is a tracking problem, not an analytics one): car_b passes
    (frames 20-87), car_a (30-130), the walker crosses the road (60-200), the
    waiter walks into the wait zone and stands 5 s (140-390), the dropper walks
    by and leaves a bag at frame 260 (200-330), a parcel lying there from the
    start is taken away at frame 200.
    """
    fps = 25.0
    # the calibrated area: a 30 m x 24 m patch of ground, near edge at the image bottom
    image_points = ((20.0, 236.0), (300.0, 236.0), (232.0, 112.0), (88.0, 112.0))
    world_points = ((0.0, 0.0), (30.0, 0.0), (30.0, 24.0), (0.0, 24.0))

    def kmh(v: float) -> float:  # metres per frame
        return v / 3.6 / fps

    def drive(name, y, x0, x1, start, v, colour, a=19.0, b=10.0):
        dur = abs(x1 - x0) / kmh(v)
        return Actor(name, "car", ((start, x0, y), (start + dur, x1, y)), a, b, "roundrect",
                     colour, world=True)

    actors = (
        drive("car_a", 7.0, -5.0, 35.0, 30, 36.0, (30, 215, 235)),       # 36 km/h, left to right
        drive("car_b", 15.0, 35.0, -5.0, 20, 54.0, (150, 40, 20)),       # 54 km/h, right to left
        # a walker crossing the road towards the camera, through the counting line
        Actor("walker", "person", ((60, 24.0, 23.0), (200, 24.0, 3.0)), 5.5, 12.0,
              "ellipse", (200, 150, 255), world=True),
        # a person who walks into the waiting zone, stands 5 s, and walks on
        Actor("waiter", "person", ((140, -2.0, 8.0), (200, 6.0, 8.0), (325, 6.0, 8.0),
                                   (390, -2.0, 8.0)), 5.5, 12.0, "ellipse", (20, 20, 125),
              world=True),
        # a person who leaves a bag at frame 260 and walks away
        Actor("dropper", "person", ((200, 32.0, 19.0), (260, 20.0, 19.0), (330, 6.0, 19.0)),
              5.5, 12.0, "ellipse", (60, 185, 255), world=True),
        Actor("bag", "bag", ((260, 20.0, 19.5), (499, 20.0, 19.5)), 5.0, 4.0, "roundrect",
              (80, 60, 5), world=True, owner="dropper"),
        # a parcel lying on the ground from the start, taken away (unseen) at frame 200
        Actor("parcel", "bag", ((0, 27.0, 3.0), (200, 27.0, 3.0)), 6.0, 4.0, "roundrect",
              (120, 20, 90), world=True),
    )
    # suggested analytics geometry, in pixels (the corners of ground-plane rectangles)
    zones = {
        "wait": ((66.4, 194.0), (113.2, 194.0), (120.9, 158.9), (81.8, 158.9)),  # 3-9 m x 5-11 m
        "bag_area": ((176.8, 133.7), (199.1, 133.7), (195.0, 117.5), (175.0, 117.5)),
    }
    lines = {
        "crossing": ((192.6, 158.9), (244.7, 158.9)),  # 20-28 m along the road, at 11 m depth
        "gate": ((160.0, 217.4), (160.0, 120.5)),  # 15 m along the road, 2-21 m deep
    }
    return Scenario("street", 320, 240, 500, fps, image_points, world_points, actors, zones, lines)


#: the scripted scenarios by name
SCENARIOS: dict[str, Scenario] = {"street": _street()}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name`` (a ``ConfigError`` listing the choices otherwise)."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ConfigError(f"unknown scenario {name!r}; choose one of: "
                          f"{', '.join(SCENARIOS)} (or 'random')") from None
