"""Synthetic video scenes with exact ground truth: the test bed and the built-in demo.

One job: render, frame by frame and in random access, a small outdoor-like scene
(textured sky and ground, optional pillar, waving foliage, cast shadows, camera
shake, illumination change, scene cut, sensor noise) in which textured coloured
blobs move, enter, leave, cross and hide, together with exact per-pixel and
per-object ground truth (foreground mask, shadow mask, visible boxes, stable ids).

The nuisances follow the taxonomy of background-subtraction difficulties of
Toyama et al., "Wallflower: Principles and Practice of Background Maintenance",
ICCV 1999 (moved objects aside: time of day = gradual illumination, light switch =
sudden illumination, waving trees, camouflage, bootstrapping = ``empty_frames``,
foreground aperture) and the CDnet 2014 categories (Wang et al., "CDnet 2014: An
Expanded Change Detection Benchmark Dataset", CVPRW 2014: shadow, camera jitter,
dynamic background).  Cast shadows darken the value and keep hue and saturation,
the shadow model of Cucchiara et al., "Detecting Moving Objects, Ghosts, and
Shadows in Video Streams", IEEE TPAMI 25(10), 2003.

Coordinates
-----------
Continuous image coordinates have the top-left image corner at ``(0, 0)``; pixel
``(row y, column x)`` covers ``[x, x + 1) x [y, y + 1)`` and is sampled at its centre.
A box ``x1, y1, x2, y2`` therefore covers columns ``x1 .. x2 - 1`` and rows
``y1 .. y2 - 1`` (the ``cv2.boundingRect`` convention: ``x2 - x1`` is the width in
pixels).  Every box in :class:`FrameTruth` is the tight bound of its mask pixels.

Examples
--------
>>> scene = SyntheticScene(n_frames=40, empty_frames=5, seed=1)
>>> image, truth = scene.render(30)
>>> image.shape, image.dtype.name, truth.mask.shape
((240, 320, 3), 'uint8', (240, 320))
>>> len(scene)
40
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, fields, replace

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.types import Frame

__all__ = ["ILLUMINATION_MODES", "FrameTruth", "ObjectSpec", "SceneConfig", "SyntheticScene"]

ILLUMINATION_MODES = ("none", "gradual", "sudden")

_SHADOW_TRUTH_FRACTION = 0.25  # a pixel is truth.shadow once darkened by >= 25 % of the full shadow
_NOISE_BANK_SIZE = 2
_NOISE_PAD = 64
_PAD = 16  # background margin around the image, in pixels

# Object colours (BGR).  Bright ones have luminance >= ~185, dark ones <= ~55; the
# ground has luminance ~90-140 and muted chroma, so every object differs from the
# background in both brightness and colour.
_BRIGHT = [
    (30, 215, 235),  # yellow
    (240, 225, 90),  # light cyan
    (200, 150, 255),  # pink
    (60, 185, 255),  # orange
    (255, 185, 160),  # light violet-blue
    (245, 150, 240),  # light magenta
]
_DARK = [
    (20, 20, 125),  # dark red
    (150, 40, 20),  # dark blue
    (120, 20, 90),  # purple
    (80, 60, 5),  # dark teal
    (15, 40, 90),  # brown
    (60, 15, 115),  # crimson
]

# Size classes at 320x240: (name, a range, b/a range or b range, shape).
_SIZE_CLASSES = (
    ("person", (5.0, 7.0), (11.0, 15.0), "ellipse"),
    ("ball", (8.0, 11.0), (8.0, 11.0), "ellipse"),
    ("car", (18.0, 24.0), (9.0, 13.0), "roundrect"),
    ("van", (12.0, 16.0), (12.0, 16.0), "roundrect"),
    ("tall", (7.0, 9.0), (18.0, 24.0), "roundrect"),
)


@dataclass(frozen=True)
class SceneConfig:
    """Parameters of a synthetic scene; every field has a default.

    Parameters
    ----------
    width, height : int
        Image size in pixels (at least 32 each).
    n_frames : int
        Scene length in frames (at least 1).
    n_objects : int
        Number of distinct moving objects (ids ``0 .. n_objects - 1``), at least 0.
    seed : int
        Seed of every random choice (textures, trajectories, colours, noise, jitter).
    empty_frames : int
        Leading frames with no objects (background warm-up / bootstrapping); at least 0.
        A value ``>= n_frames`` gives a scene of background only.
    noise_sigma : float
        Standard deviation of the additive Gaussian sensor noise, grey levels.
    illumination : str
        ``"none"``, ``"gradual"`` or ``"sudden"`` global brightness change.
    illumination_frame : int
        Frame of the sudden change, or centre of the gradual ramp.
    illumination_gain : float
        Brightness factor after the change (the gradual mode ramps from 1 to it).
    shadows : bool
        Objects cast a soft shadow on the ground: the background value is scaled by
        ``shadow_strength`` with hue and saturation kept (Cucchiara et al., 2003).
    jitter : float
        Camera shake: standard deviation in pixels of a per-frame random shift of the
        whole image (sub-pixel); ground truth is shifted with it.
    waving : bool
        A patch of moving background texture (a tree crown whose leaves oscillate). It is
        background in the ground truth.
    occluder : bool
        A static full-height pillar (part of the background) that objects pass behind.
        The highest non-reentering id is then made small and slow enough to be fully
        hidden behind it for several frames (when the scene is long enough).
    enter_leave : bool
        Objects enter and leave through the image borders; otherwise they appear after
        ``empty_frames`` inside the image and bounce within it until the end.
    cut_frame : int or None
        Frame where the background switches to another scene (a scene cut).
    fps : float
        Frame rate used for ``Frame.timestamp`` (``index / fps``).
    illumination_ramp : int
        Length in frames of the gradual illumination ramp (centred on
        ``illumination_frame``).
    shadow_strength : float
        Value factor inside a cast shadow, in ``(0, 1)``.
    reenter : bool
        Object 0 crosses the image, leaves it, stays out for a while, and re-enters with
        the same id (and appearance).
    scenario : str
        ``"random"`` (objects planned from the seed, as above) or the name of a scripted
        scene of :mod:`livetrack.scenarios` (``"street"``): its actors replace the random
        objects (``n_objects``, ``reenter`` and the pillar's hider do not apply) and
        :attr:`SyntheticScene.scenario` answers the analytics ground truth.  Its geometry
        is scaled to ``width`` x ``height``.

    Raises
    ------
    ConfigError
        On any invalid value (checked at construction).
    """

    width: int = 320
    height: int = 240
    n_frames: int = 200
    n_objects: int = 4
    seed: int = 0
    empty_frames: int = 20
    noise_sigma: float = 2.0
    illumination: str = "none"
    illumination_frame: int = 120
    illumination_gain: float = 1.35
    shadows: bool = False
    jitter: float = 0.0
    waving: bool = False
    occluder: bool = False
    enter_leave: bool = True
    cut_frame: int | None = None
    fps: float = 25.0
    illumination_ramp: int = 60
    shadow_strength: float = 0.6
    reenter: bool = False
    scenario: str = "random"

    def __post_init__(self) -> None:
        def is_int(v: object) -> bool:
            return isinstance(v, int | np.integer) and not isinstance(v, bool)

        def is_num(v: object) -> bool:
            return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)

        for name in ("width", "height", "n_frames", "n_objects", "seed", "empty_frames",
                     "illumination_frame", "illumination_ramp"):
            if not is_int(getattr(self, name)):
                raise ConfigError(
                    f"SceneConfig.{name}={getattr(self, name)!r} is not an integer; pass an int"
                )
        for name in ("noise_sigma", "illumination_gain", "jitter", "fps", "shadow_strength"):
            if not is_num(getattr(self, name)) or not math.isfinite(getattr(self, name)):
                raise ConfigError(
                    f"SceneConfig.{name}={getattr(self, name)!r} is not a finite number; pass a float"
                )
        for name in ("shadows", "waving", "occluder", "enter_leave", "reenter"):
            if not isinstance(getattr(self, name), bool | np.bool_):
                raise ConfigError(
                    f"SceneConfig.{name}={getattr(self, name)!r} is not a bool; pass True or False"
                )
        checks = [
            (self.width >= 32, f"width={self.width} is below 32; use width >= 32"),
            (self.height >= 32, f"height={self.height} is below 32; use height >= 32"),
            (self.n_frames >= 1, f"n_frames={self.n_frames} must be at least 1"),
            (self.n_objects >= 0, f"n_objects={self.n_objects} is negative; use n_objects >= 0"),
            (self.seed >= 0, f"seed={self.seed} is negative; use a seed >= 0"),
            (self.empty_frames >= 0,
             f"empty_frames={self.empty_frames} is negative; use empty_frames >= 0"),
            (self.noise_sigma >= 0, f"noise_sigma={self.noise_sigma} is negative; use >= 0"),
            (self.illumination in ILLUMINATION_MODES,
             f"illumination={self.illumination!r} is unknown; use one of {ILLUMINATION_MODES}"),
            (self.illumination_gain > 0,
             f"illumination_gain={self.illumination_gain} must be positive"),
            (self.illumination_ramp >= 1,
             f"illumination_ramp={self.illumination_ramp} must be at least 1 frame"),
            (self.jitter >= 0, f"jitter={self.jitter} is negative; use a std >= 0 in pixels"),
            (self.jitter <= min(self.width, self.height) / 8,
             f"jitter={self.jitter} is too large for a {self.width}x{self.height} image; "
             f"use at most {min(self.width, self.height) / 8:g} pixels"),
            (self.fps > 0, f"fps={self.fps} must be positive"),
            (0 < self.shadow_strength < 1,
             f"shadow_strength={self.shadow_strength} must lie in (0, 1)"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"SceneConfig.{message}")
        if self.scenario != "random":
            from livetrack.scenarios import get_scenario

            try:
                get_scenario(self.scenario)
            except ConfigError as exc:
                raise ConfigError(f"SceneConfig.scenario: {exc}") from None
        if self.cut_frame is not None and (
            not is_int(self.cut_frame) or not 0 < self.cut_frame < self.n_frames
        ):
            raise ConfigError(
                f"SceneConfig.cut_frame={self.cut_frame!r} must be None or an int in "
                f"(0, n_frames={self.n_frames})"
            )


@dataclass(frozen=True)
class ObjectSpec:
    """Appearance and role of one synthetic object.

    Attributes
    ----------
    id : int
        Stable object id (the value in ``FrameTruth.ids``).
    shape : str
        ``"ellipse"`` or ``"roundrect"`` (a superellipse of exponent 4).
    a, b : float
        Horizontal and vertical semi-axes in pixels.
    color : tuple[int, int, int]
        Mean BGR colour before illumination.
    speed : float
        Speed along its path in pixels per frame.
    role : str
        ``"regular"``, ``"crossing"`` (one of a pair that is made to cross, the nearer
        one occluding the other), ``"reenter"`` (leaves and comes back) or ``"hider"``
        (fully hidden behind the pillar for several frames).
    """

    id: int
    shape: str
    a: float
    b: float
    color: tuple[int, int, int]
    speed: float
    role: str = "regular"


@dataclass(slots=True)
class FrameTruth:
    """Exact ground truth of one rendered frame.

    Attributes
    ----------
    index : int
        Frame index.
    mask : np.ndarray
        ``H x W`` bool, visible object pixels (foreground).
    shadow : np.ndarray
        ``H x W`` bool, cast-shadow pixels (not foreground, disjoint from ``mask``).
    boxes : np.ndarray
        ``(N, 4)`` float32 ``xyxy`` tight boxes of the visible part of each visible object.
    ids : np.ndarray
        ``(N,)`` int32 ids of those objects, stable over the scene.
    background : np.ndarray
        ``H x W x 3`` uint8 clean background of this frame (illumination, jitter and
        waving applied; no objects, shadows or noise).
    labels : np.ndarray
        ``H x W`` int32 object id of each visible pixel, ``-1`` elsewhere.
    full_boxes : np.ndarray
        ``(N, 4)`` float32 boxes of the whole (unoccluded) shapes of ``ids``, clipped to
        the image.
    visible_fraction : np.ndarray
        ``(N,)`` float32 fraction of each object's in-image shape that is visible.
    hidden_ids : np.ndarray
        ``(M,)`` int32 ids of objects inside the field of view but fully occluded (by the
        pillar or by other objects); they have no entry in ``ids``.
    hidden_boxes : np.ndarray
        ``(M, 4)`` float32 full boxes of the hidden objects, clipped to the image.
    gain : float
        Global illumination gain of this frame.
    offset : tuple[float, float]
        Camera shift ``(dx, dy)`` in pixels: image pixel ``(x, y)`` shows the scene point
        ``(x + dx, y + dy)``.
    """

    index: int
    mask: np.ndarray = field(repr=False)
    shadow: np.ndarray = field(repr=False)
    boxes: np.ndarray
    ids: np.ndarray
    background: np.ndarray = field(repr=False)
    labels: np.ndarray = field(repr=False)
    full_boxes: np.ndarray = field(repr=False)
    visible_fraction: np.ndarray = field(repr=False)
    hidden_ids: np.ndarray = field(repr=False)
    hidden_boxes: np.ndarray = field(repr=False)
    gain: float = 1.0
    offset: tuple[float, float] = (0.0, 0.0)


# --------------------------------------------------------------------------- textures


def _smooth_noise(rng: np.random.Generator, h: int, w: int, cells: tuple[int, int],
                  channels: int = 1) -> np.ndarray:
    """Unit-ish std noise, smooth at the scale of ``cells`` (rows, cols) grid cells."""
    gh, gw = max(2, cells[0]), max(2, cells[1])
    coarse = rng.standard_normal((gh, gw, channels)).astype(np.float32)
    out = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    return out.reshape(h, w, channels)


def _background(rng: np.random.Generator, h: int, w: int, horizon: int, sky: np.ndarray,
                ground: np.ndarray, scale: float) -> np.ndarray:
    """A float32 BGR background: sky gradient with buildings above ``horizon``, ground below,
    smooth low-frequency colour variation plus fine static detail."""
    yy = np.arange(h, dtype=np.float32)[:, None, None]
    t_sky = np.clip(yy / max(horizon, 1), 0, 1)
    t_ground = np.clip((yy - horizon) / max(h - horizon, 1), 0, 1)
    sky_col = sky * (1.12 - 0.18 * t_sky)
    ground_col = ground * (0.88 + 0.2 * t_ground)
    blend = np.clip(yy - horizon + 1.5, 0, 3) / 3.0
    img = np.broadcast_to(sky_col * (1 - blend) + ground_col * blend, (h, w, 3)).copy()

    # Buildings on the horizon: strong static edges.
    n_buildings = int(rng.integers(3, 6))
    for _ in range(n_buildings):
        bw = int(rng.uniform(0.06, 0.16) * w)
        bh = int(rng.uniform(0.1, 0.25) * horizon * 2.2)
        x0 = int(rng.uniform(-0.05, 1.0) * w)
        y0 = max(0, horizon - bh)
        tone = sky * rng.uniform(0.55, 0.85) + rng.uniform(-12, 12, 3)
        img[y0:horizon, max(x0, 0):max(0, min(x0 + bw, w))] = tone
        win = max(2, int(3 * scale))
        for wy in range(y0 + win, horizon - win, 3 * win):
            for wx in range(x0 + win, x0 + bw - win, 3 * win):
                if 0 <= wx < w:
                    img[wy:wy + win, wx:min(wx + win, w)] = tone * 0.7

    # Ground paving lines (denser towards the horizon).
    n_lines = 6
    for k in range(1, n_lines + 1):
        y = int(horizon + (h - horizon) * (k / n_lines) ** 1.6)
        if y < h:
            img[y:y + max(1, int(scale))] *= 0.88

    lum = _smooth_noise(rng, h, w, (5, 7)) * 9.0
    chroma = _smooth_noise(rng, h, w, (4, 6), 3) * 7.0
    mid = _smooth_noise(rng, h, w, (max(2, h // 12), max(2, w // 12))) * 6.0
    fine = cv2.GaussianBlur(rng.standard_normal((h, w, 3)).astype(np.float32), (0, 0), 0.7)
    img += lum + chroma + mid + fine * 10.0
    return np.clip(img, 0, 255).astype(np.float32)


def _draw_pillar(img: np.ndarray, x0: int, x1: int, rng: np.random.Generator) -> None:
    """Paint a grey full-height cylindrical pillar over columns ``[x0, x1)`` in place."""
    h = img.shape[0]
    u = (np.arange(x1 - x0, dtype=np.float32) + 0.5) / (x1 - x0)
    shade = 0.6 + 0.5 * np.sin(np.pi * u)
    grooves = 1.0 + 0.06 * np.cos(2 * np.pi * u * 3)
    base = np.array([118.0, 124.0, 130.0], np.float32)
    col = (shade * grooves)[None, :, None] * base
    detail = cv2.GaussianBlur(rng.standard_normal((h, x1 - x0)).astype(np.float32),
                              (0, 0), 1.0) * 8.0
    img[:, x0:x1] = np.clip(col + detail[..., None], 0, 255)


def _foliage(rng: np.random.Generator, h: int, w: int, scale: float) -> np.ndarray:
    """A float32 4-channel (BGR + alpha) tree crown of size ``h x w``."""
    n = cv2.GaussianBlur(rng.standard_normal((h, w)).astype(np.float32), (0, 0), 1.4 * scale)
    n /= n.std() + 1e-6
    leaves = np.clip(0.5 + 1.5 * n, 0, 1)[..., None]
    light = np.array([60, 165, 95], np.float32)
    dark = np.array([25, 70, 35], np.float32)
    rgb = dark + (light - dark) * leaves
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r = np.sqrt(((xx - w / 2) / (w / 2 * 0.9)) ** 2 + ((yy - h / 2) / (h / 2 * 0.9)) ** 2)
    r = r + 0.12 * _smooth_noise(rng, h, w, (6, 6))[..., 0]
    alpha = np.clip((1.0 - r) / 0.1, 0, 1)[..., None]
    return np.concatenate([rgb, alpha], axis=2).astype(np.float32)


def _object_texture(rng: np.random.Generator, spec: ObjectSpec, ph: int, pw: int) -> np.ndarray:
    """A float32 BGR texture patch ``(2 ph + 1) x (2 pw + 1)`` for one object."""
    hh, ww = 2 * ph + 1, 2 * pw + 1
    yy, xx = np.mgrid[-ph:ph + 1, -pw:pw + 1].astype(np.float32)
    theta = rng.uniform(0, np.pi)
    period = rng.uniform(5.0, 9.0)
    stripes = np.sin(2 * np.pi * (xx * np.cos(theta) + yy * np.sin(theta)) / period)
    blotches = _smooth_noise(rng, hh, ww, (4, 4))[..., 0]
    shading = -0.08 * yy / max(spec.b, 1.0)
    mod = 1.0 + 0.09 * stripes + 0.06 * blotches + shading
    return (mod[..., None] * np.asarray(spec.color, np.float32)).astype(np.float32)


# --------------------------------------------------------------------------- trajectories


def _bounce(p0: float, v: float, t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Position at times ``t`` of a point starting at ``p0`` with velocity ``v`` reflected
    between ``lo`` and ``hi``."""
    span = hi - lo
    if span <= 0:
        return np.full(t.shape, (lo + hi) / 2.0)
    q = np.mod(p0 - lo + v * t, 2 * span)
    return lo + np.where(q <= span, q, 2 * span - q)


@dataclass
class _Plan:
    specs: list[ObjectSpec]
    cx: np.ndarray  # (n_obj, n_frames) float64 centre x, continuous image coords
    cy: np.ndarray
    active: np.ndarray  # (n_obj, n_frames) bool: on its path (possibly outside the view)


class SyntheticScene:
    """A deterministic synthetic video with exact ground truth.

    ``render(i)`` depends only on ``(config, i)``: frames can be rendered in any order
    and iterating twice gives identical frames.  Object trajectories, textures and the
    per-frame random draws (jitter, noise) are fixed from ``config.seed`` at
    construction.

    Parameters
    ----------
    config : SceneConfig or None
        The scene parameters; default ``SceneConfig()``.
    **overrides
        Field overrides of ``config`` (e.g. ``SyntheticScene(n_objects=6, seed=3)``).

    Attributes
    ----------
    config : SceneConfig
        The effective configuration.
    objects : list[ObjectSpec]
        Appearance and role of each object, indexed by id.
    fps : float
        Frame rate of the timestamps.

    Raises
    ------
    ConfigError
        On an unknown override name or an invalid value.

    Examples
    --------
    >>> scene = SyntheticScene(n_frames=30, empty_frames=2, occluder=True, seed=2)
    >>> frame, truth = next(iter(scene))
    >>> frame.index, truth.ids.size
    (0, 0)
    """

    def __init__(self, config: SceneConfig | None = None, **overrides: object) -> None:
        if config is None:
            config = SceneConfig()
        if not isinstance(config, SceneConfig):
            raise ConfigError(
                f"SyntheticScene config={type(config).__name__} is not a SceneConfig; "
                "pass SceneConfig(...) or keyword overrides"
            )
        known = {f.name for f in fields(SceneConfig)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ConfigError(
                f"SyntheticScene got unknown option(s) {unknown}; valid ones: {sorted(known)}"
            )
        if overrides:
            config = replace(config, **overrides)
        self.config = config
        self.fps = float(config.fps)
        c = config
        W, H = c.width, c.height
        self._scale = min(W / 320.0, H / 240.0)
        self._horizon = int(round(0.35 * H))
        # Backgrounds are generated with a fixed margin so that the texture does not depend
        # on ``jitter`` (a jittered scene shows the same world as its steady twin).
        self._margin = max(_PAD, int(math.ceil(3 * c.jitter)) + 1)
        ss = np.random.SeedSequence(c.seed)
        r_bg, r_bg2, r_obj, r_tex, r_jit, r_noise, r_wave = (
            np.random.default_rng(s) for s in ss.spawn(7)
        )

        # Pillar (scene coordinates).
        self._pillar = None
        if c.occluder:
            pw = max(8, int(round(0.09 * W)))
            px0 = int(round(0.6 * W))
            self._pillar = (px0, px0 + pw)

        # Backgrounds with margin for the jitter.
        m = self._margin
        ch, cw = H + 2 * _PAD, W + 2 * _PAD
        sky_a, ground_a = np.float32([172, 152, 136]), np.float32([96, 122, 110])
        sky_b, ground_b = np.float32([118, 142, 168]), np.float32([82, 102, 132])
        self._canvases = [_background(r_bg, ch, cw, self._horizon + _PAD, sky_a, ground_a,
                                      self._scale)]
        if c.cut_frame is not None:
            self._canvases.append(_background(r_bg2, ch, cw, self._horizon + _PAD, sky_b,
                                              ground_b, self._scale))
        if m > _PAD:
            self._canvases = [cv2.copyMakeBorder(cv, *([m - _PAD] * 4), cv2.BORDER_REFLECT)
                              for cv in self._canvases]
        if self._pillar is not None:
            for canvas in self._canvases:
                _draw_pillar(canvas, self._pillar[0] + m, self._pillar[1] + m, r_bg)

        # Waving foliage (scene coordinates of its texture origin).
        self._foliage = None
        if c.waving:
            fw = max(8, int(round(0.28 * W)))
            fh = max(8, int(round(0.36 * H)))
            self._foliage = _foliage(r_wave, fh, fw, max(self._scale, 0.5))
            self._foliage_origin = (0.04 * W, 0.015 * H)
            self._wave_amp = 2.5 * max(self._scale, 0.4)
            self._wave_phase = r_wave.uniform(0, 2 * np.pi, 2)

        # Objects.
        self.scenario = None
        if c.scenario != "random":
            from livetrack.scenarios import get_scenario

            self.scenario = get_scenario(c.scenario)
        plan = self._plan(r_obj) if self.scenario is None else self._scripted_plan()
        self.objects = plan.specs
        self._cx, self._cy, self._active = plan.cx, plan.cy, plan.active
        depth = [
            float(np.mean((plan.cy[k] + s.b)[plan.active[k]])) if plan.active[k].any() else 0.0
            for k, s in enumerate(plan.specs)
        ]
        self._order = sorted(range(len(plan.specs)), key=lambda k: (depth[k], k))
        self._textures = []
        self._tex_pad = []
        for spec in plan.specs:
            ph, pw_ = int(math.ceil(spec.b)) + 4, int(math.ceil(spec.a)) + 4
            self._textures.append(_object_texture(r_tex, spec, ph, pw_))
            self._tex_pad.append((ph, pw_))

        # Per-frame random draws.
        if c.jitter > 0:
            off = r_jit.standard_normal((c.n_frames, 2)) * c.jitter
            self._offsets = np.clip(off, -3 * c.jitter, 3 * c.jitter)
        else:
            self._offsets = np.zeros((c.n_frames, 2))
        self._noise_bank = None
        if c.noise_sigma > 0:
            # Noise fields drawn once; frame i reads a window at a random offset of a random
            # field, so each pixel's noise is independent across frames (except in the
            # 1 / (2 * 65**2) chance that two frames pick the same window), at the cost of
            # one add instead of ~5 ms of Gaussian draws per 320x240 frame.
            self._noise_bank = r_noise.standard_normal(
                (_NOISE_BANK_SIZE, H + _NOISE_PAD, W + _NOISE_PAD, 3), dtype=np.float32
            )
            self._noise_bank *= np.float32(c.noise_sigma)
            self._noise_pick = np.stack([
                r_noise.integers(0, _NOISE_BANK_SIZE, c.n_frames),
                r_noise.integers(0, _NOISE_PAD + 1, c.n_frames),
                r_noise.integers(0, _NOISE_PAD + 1, c.n_frames),
            ], axis=1)

    # ----------------------------------------------------------------- planning

    def _plan(self, rng: np.random.Generator) -> _Plan:
        c = self.config
        W, H, n, T = c.width, c.height, c.n_objects, c.n_frames
        sc = self._scale
        t = np.arange(T, dtype=np.float64)
        active_len = max(1, T - c.empty_frames)
        ground_top = self._horizon + 0.25 * (H - self._horizon)
        lane_lo, lane_hi = ground_top, H - 3.0

        # Colours: alternate bright and dark, each list shuffled by the seed.
        bright = [_BRIGHT[i] for i in rng.permutation(len(_BRIGHT))]
        dark = [_DARK[i] for i in rng.permutation(len(_DARK))]
        classes = [_SIZE_CLASSES[i] for i in rng.permutation(len(_SIZE_CLASSES))]

        roles = ["regular"] * n
        if c.reenter and n >= 1:
            roles[0] = "reenter"
        if self._pillar is not None:
            for k in range(n - 1, -1, -1):
                if roles[k] == "regular":
                    roles[k] = "hider"
                    break
        regular = [k for k in range(n) if roles[k] == "regular"]
        if len(regular) >= 2:
            roles[regular[0]] = roles[regular[1]] = "crossing"
        crossing = [k for k in range(n) if roles[k] == "crossing"]

        specs: list[ObjectSpec] = []
        cx = np.full((n, T), np.nan)
        cy = np.full((n, T), np.nan)
        active = np.zeros((n, T), bool)
        lanes = rng.uniform(lane_lo, lane_hi, max(n, 1))
        if len(crossing) == 2:
            lanes[crossing[1]] = np.clip(lanes[crossing[0]] + rng.choice([-1, 1])
                                         * rng.uniform(3, 8) * sc, lane_lo, lane_hi)

        for k in range(n):
            name, ar, br, shape = classes[k % len(classes)]
            a = max(2.5, rng.uniform(*ar) * sc)
            b = max(2.5, rng.uniform(*br) * sc)
            speed = rng.uniform(1.0, 3.0) * max(sc, 0.3)
            color = (bright if k % 2 == 0 else dark)[(k // 2) % 6]
            if k >= 12:  # more objects than palette entries: vary the shade
                f = 0.85 + 0.3 * rng.random()
                color = tuple(int(np.clip(v * f, 0, 255)) for v in color)
            if roles[k] == "hider":
                pw = self._pillar[1] - self._pillar[0]
                a = min(a, 0.25 * pw)
                shape = "ellipse"
                speed = float(np.clip((pw - 2 * a - 1) / 8.0, 0.4, speed))
            specs.append(ObjectSpec(k, shape, float(a), float(b), tuple(int(v) for v in color),
                                    float(speed), roles[k]))
        specs_by_id = specs

        def linear(k: int, t0: float, x0: float, y0: float, x1: float, y1: float,
                   speed: float) -> float:
            """Fill a straight segment from (x0, y0) at frame t0; return its end frame."""
            length = math.hypot(x1 - x0, y1 - y0)
            dur = length / speed
            sel = (t >= t0) & (t <= t0 + dur)
            frac = (t[sel] - t0) / dur
            cx[k, sel] = x0 + (x1 - x0) * frac
            cy[k, sel] = y0 + (y1 - y0) * frac
            active[k, sel] = True
            return t0 + dur

        def fit_speed(length: float, speed: float, frames: float) -> float:
            return max(speed, length / max(frames, 1.0)) if frames > 0 else speed

        e0 = float(c.empty_frames)
        for k, spec in enumerate(specs_by_id):
            a, b, s = spec.a, spec.b, spec.speed
            lane_cy = lanes[k] - b
            left, right = -a - 1.0, W + a + 1.0
            if spec.role == "reenter":
                gap = max(10.0, 0.1 * active_len)
                s = min(fit_speed(right - left, s, active_len - gap - 30), 8.0 * max(sc, 0.3))
                t1 = linear(k, e0, left, lane_cy, right, lane_cy, s)
                lane2 = rng.uniform(lane_lo, lane_hi) - b
                linear(k, math.ceil(t1 + gap), right, lane2, left, lane2, s)
                specs[k] = replace(spec, speed=float(s))
                continue
            if not c.enter_leave:
                sel = t >= e0
                tt = t[sel] - e0
                if spec.role == "hider":
                    x0 = rng.uniform(self._pillar[1] + a + 2, W - a - 1) if (
                        self._pillar[1] + a + 2 < W - a - 1) else W - a - 1
                    xs = _bounce(x0, -s, tt, a + 1, W - a - 1)
                    ys = np.full(tt.shape, lane_cy)
                elif spec.role == "crossing":
                    sign = 1.0 if k == crossing[0] else -1.0
                    x0 = 0.2 * W if sign > 0 else 0.8 * W
                    xs = _bounce(x0, sign * s, tt, a + 1, W - a - 1)
                    ys = np.full(tt.shape, lane_cy)
                else:
                    ang = rng.uniform(-0.35, 0.35) + (np.pi if rng.random() < 0.5 else 0.0)
                    x0 = rng.uniform(a + 1, max(a + 1, W - a - 1))
                    xs = _bounce(x0, s * math.cos(ang), tt, a + 1, W - a - 1)
                    ys = _bounce(lane_cy, s * math.sin(ang), tt, max(b + 1, lane_lo - b),
                                 H - b - 1)
                cx[k, sel], cy[k, sel], active[k, sel] = xs, ys, True
                continue
            if spec.role == "hider":
                pc = 0.5 * (self._pillar[0] + self._pillar[1])
                t_reach = (right - pc) / s
                t0 = max(e0, e0 + 0.5 * active_len - t_reach)
                linear(k, t0, right, lane_cy, left, lane_cy, s)
                continue
            if spec.role == "crossing":
                continue  # planned as a pair below
            # Regular object: through a side border or from the bottom border.
            if k % 3 == 2:
                x0, y0 = rng.uniform(0.2, 0.8) * W, H + b + 1.0
                x1 = right if rng.random() < 0.5 else left
                y1 = lane_cy
            else:
                go_right = rng.random() < 0.5
                x0, x1 = (left, right) if go_right else (right, left)
                y0 = y1 = lane_cy
            length = math.hypot(x1 - x0, y1 - y0)
            s = fit_speed(length, s, 0.85 * active_len)
            dur = length / s
            t0 = e0 + rng.uniform(0, 1) * max(0.0, active_len - dur - 2)
            if k == min((j for j in range(n) if specs[j].role == "regular"), default=-1):
                t0 = e0
            linear(k, t0, x0, y0, x1, y1, s)
            specs[k] = replace(spec, speed=float(s))

        if c.enter_leave and len(crossing) == 2:
            ka, kb = crossing
            sa_, sb_ = specs[ka], specs[kb]
            ta = fit_speed(W + 2 * sa_.a + 2, sa_.speed, 0.6 * active_len)
            tb = fit_speed(W + 2 * sb_.a + 2, sb_.speed, 0.6 * active_len)
            specs[ka], specs[kb] = replace(sa_, speed=float(ta)), replace(sb_, speed=float(tb))
            la, lb = lanes[ka] - sa_.b, lanes[kb] - sb_.b
            xm = 0.35 * W
            ra = (xm + sa_.a + 1.0) / ta
            rb = (W + sb_.a + 1.0 - xm) / tb
            tm = e0 + max(ra, rb) + 0.05 * active_len
            linear(ka, tm - ra, -sa_.a - 1.0, la, W + sa_.a + 1.0, la, ta)
            linear(kb, tm - rb, W + sb_.a + 1.0, lb, -sb_.a - 1.0, lb, tb)

        # Small vertical wobble (gait), deterministic per object.
        for k, spec in enumerate(specs):
            if spec.role == "hider":
                continue
            amp = rng.uniform(0.0, 0.8) * max(sc, 0.3)
            per = rng.uniform(18, 40)
            phase = rng.uniform(0, 2 * np.pi)
            cy[k] += amp * np.sin(2 * np.pi * t / per + phase)
        return _Plan(specs, cx, cy, active)

    def _scripted_plan(self) -> _Plan:
        """The actors of :attr:`scenario` as objects: ground point = bottom centre."""
        c, sc = self.config, self.scenario
        assert sc is not None
        sx, sy = c.width / sc.width, c.height / sc.height
        size = min(sx, sy)
        n = len(sc.actors)
        cx = np.full((n, c.n_frames), np.nan)
        cy = np.full((n, c.n_frames), np.nan)
        specs = []
        for k, actor in enumerate(sc.actors):
            g = sc.ground_path(k, c.n_frames)
            a, b = actor.a * size, actor.b * size
            cx[k], cy[k] = g[:, 0] * sx, g[:, 1] * sy - b
            step = np.hypot(*np.diff(g, axis=0).T)
            speed = float(np.nanmax(step)) if np.isfinite(step).any() else 0.0
            specs.append(ObjectSpec(k, actor.shape, float(a), float(b), actor.color, speed,
                                    "scripted"))
        return _Plan(specs, cx, cy, np.isfinite(cx))

    # ----------------------------------------------------------------- queries

    def __len__(self) -> int:
        return self.config.n_frames

    def gain(self, index: int) -> float:
        """Global illumination gain of frame ``index``."""
        c = self.config
        if c.illumination == "sudden":
            return float(c.illumination_gain) if index >= c.illumination_frame else 1.0
        if c.illumination == "gradual":
            u = (index - (c.illumination_frame - c.illumination_ramp / 2.0)) / c.illumination_ramp
            u = min(max(u, 0.0), 1.0)
            return float(1.0 + (c.illumination_gain - 1.0) * u * u * (3.0 - 2.0 * u))
        return 1.0

    @property
    def pillar(self) -> tuple[int, int] | None:
        """Columns ``[x0, x1)`` of the occluder pillar in scene coordinates, or None."""
        return self._pillar

    @property
    def horizon(self) -> int:
        """First image row of the ground (scene coordinates); shadows fall only below it."""
        return self._horizon

    def offset(self, index: int) -> tuple[float, float]:
        """Camera shift ``(dx, dy)`` of frame ``index`` in pixels."""
        return float(self._offsets[index, 0]), float(self._offsets[index, 1])

    def trajectory(self, object_id: int) -> tuple[np.ndarray, np.ndarray]:
        """Scene-coordinate centres and activity of one object over the whole scene.

        Returns
        -------
        centres : np.ndarray
            ``(n_frames, 2)`` float64 ``x, y`` centre (NaN where not active), continuous
            coordinates before camera jitter.
        active : np.ndarray
            ``(n_frames,)`` bool, the object is on its path (it may be outside the view).
        """
        if not 0 <= object_id < len(self.objects):
            raise ConfigError(
                f"trajectory: object_id={object_id} is not in [0, {len(self.objects)})"
            )
        return (np.stack([self._cx[object_id], self._cy[object_id]], axis=1),
                self._active[object_id].copy())

    # ----------------------------------------------------------------- rendering

    def _clean_background(self, index: int, ox: float, oy: float) -> np.ndarray:
        c = self.config
        W, H, m = c.width, c.height, self._margin
        canvas = self._canvases[1 if c.cut_frame is not None and index >= c.cut_frame else 0]
        if ox == 0.0 and oy == 0.0:
            bg = canvas[m:m + H, m:m + W].copy()
        else:
            M = np.float32([[1, 0, m + ox], [0, 1, m + oy]])
            # The margin covers the largest shift, so the constant border is never sampled.
            bg = cv2.warpAffine(canvas, M, (W, H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
        if self._foliage is not None:
            fh, fw = self._foliage.shape[:2]
            fx0, fy0 = self._foliage_origin
            A = self._wave_amp
            x0 = max(0, int(math.floor(fx0 - ox - A - 1)))
            x1 = min(W, int(math.ceil(fx0 + fw - ox + A + 1)))
            y0 = max(0, int(math.floor(fy0 - oy - A - 1)))
            y1 = min(H, int(math.ceil(fy0 + fh - oy + A + 1)))
            if x1 > x0 and y1 > y0:
                X = np.arange(x0, x1, dtype=np.float32) + ox
                Y = np.arange(y0, y1, dtype=np.float32) + oy
                ph = 2 * np.pi * index / 17.0
                p0, p1 = self._wave_phase
                s = 0.09 / max(self._scale, 0.4)
                # Travelling waves sin(a + kx X + ky Y), evaluated as separable outer products.
                dx = (0.7 * A) * _plane_wave(ph + p0, s, X, 0.6 * s, Y)
                dx += (0.3 * A) * _plane_wave(2.3 * ph + p1, -0.8 * s, X, 1.3 * s, Y)
                dy = (0.5 * A) * _plane_wave(1.4 * ph + p1, 0.7 * s, X, -s, Y)
                dx += (X - fx0)[None, :]
                dy += (Y - fy0)[:, None]
                leaf = cv2.remap(self._foliage, dx, dy, cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0)
                alpha = leaf[..., 3:4]
                region = bg[y0:y1, x0:x1]
                region += alpha * (leaf[..., :3] - region)
        return bg

    def render(self, index: int) -> tuple[np.ndarray, FrameTruth]:
        """Render frame ``index`` and its ground truth.

        Parameters
        ----------
        index : int
            Frame index in ``[0, n_frames)``.

        Returns
        -------
        image : np.ndarray
            ``H x W x 3`` uint8 BGR frame.
        truth : FrameTruth
            Its exact ground truth.

        Raises
        ------
        ConfigError
            When ``index`` is outside ``[0, n_frames)``.
        """
        c = self.config
        if not isinstance(index, int | np.integer) or not 0 <= index < c.n_frames:
            raise ConfigError(
                f"SyntheticScene.render: frame index {index!r} is outside [0, {c.n_frames})"
            )
        index = int(index)
        W, H = c.width, c.height
        ox, oy = self.offset(index)
        bg = self._clean_background(index, ox, oy)
        img = bg.copy()
        labels = np.full((H, W), -1, np.int32)

        # Pillar columns in image coordinates (pixel centre x + 0.5 + ox inside the pillar).
        pc0 = pc1 = 0
        if self._pillar is not None:
            pc0 = min(W, max(0, int(math.ceil(self._pillar[0] - 0.5 - ox))))
            pc1 = min(W, max(0, int(math.ceil(self._pillar[1] - 0.5 - ox))))

        # Objects in view this frame (image coordinates).
        live = [k for k in self._order if self._active[k, index]]
        geo = {}
        for k in live:
            spec = self.objects[k]
            cxi, cyi = self._cx[k, index] - ox, self._cy[k, index] - oy
            x0 = max(0, int(math.floor(cxi - spec.a)) - 1)
            x1 = min(W, int(math.ceil(cxi + spec.a)) + 1)
            y0 = max(0, int(math.floor(cyi - spec.b)) - 1)
            y1 = min(H, int(math.ceil(cyi + spec.b)) + 1)
            geo[k] = (cxi, cyi, x0, x1, y0, y1)

        # Cast shadows: value scaled, chroma kept (Cucchiara et al., 2003).
        factor = None
        if c.shadows and live:
            factor = np.ones((H, W), np.float32)
            k_min = float(c.shadow_strength)
            hz = max(0, int(math.ceil(self._horizon - 0.5 - oy)))
            sy0, sy1 = H, 0
            for k in live:
                spec = self.objects[k]
                cxi, cyi = geo[k][:2]
                sx, sy = cxi + 0.5 * spec.a, cyi + 0.95 * spec.b
                sa = 1.25 * spec.a + 0.25 * spec.b
                sb = max(2.5, 0.28 * spec.b + 0.1 * spec.a)
                x0 = max(0, int(math.floor(sx - sa)))
                x1 = min(W, int(math.ceil(sx + sa)) + 1)
                y0 = max(hz, int(math.floor(sy - sb)))
                y1 = min(H, int(math.ceil(sy + sb)) + 1)
                if x1 <= x0 or y1 <= y0:
                    continue
                u = (np.arange(x0, x1, dtype=np.float32) + 0.5 - sx) / sa
                v = (np.arange(y0, y1, dtype=np.float32) + 0.5 - sy) / sb
                r = np.sqrt(u[None, :] ** 2 + v[:, None] ** 2)
                f = 1.0 - (1.0 - k_min) * np.clip((1.0 - r) / 0.12, 0.0, 1.0)
                np.minimum(factor[y0:y1, x0:x1], f, out=factor[y0:y1, x0:x1])
                sy0, sy1 = min(sy0, y0), max(sy1, y1)
            if pc1 > pc0:
                factor[:, pc0:pc1] = 1.0
            if sy1 > sy0:  # only the rows that hold shadows
                band = img[sy0:sy1]
                cv2.multiply(band, cv2.merge([factor[sy0:sy1]] * 3), dst=band)

        # Objects, far to near (nearer ones occlude farther ones).
        shapes = {}
        for k in live:
            spec = self.objects[k]
            cxi, cyi, x0, x1, y0, y1 = geo[k]
            if x1 <= x0 or y1 <= y0:
                continue
            u = (np.arange(x0, x1, dtype=np.float32) + 0.5 - cxi) / spec.a
            v = (np.arange(y0, y1, dtype=np.float32) + 0.5 - cyi) / spec.b
            if spec.shape == "ellipse":
                inside = (u[None, :] ** 2 + v[:, None] ** 2) <= 1.0
            else:
                inside = (u[None, :] ** 4 + v[:, None] ** 4) <= 1.0
            if not inside.any():
                continue
            shapes[k] = inside
            ph, pw = self._tex_pad[k]
            ty0 = y0 - int(math.floor(cyi)) + ph
            tx0 = x0 - int(math.floor(cxi)) + pw
            tex = self._textures[k][ty0:ty0 + (y1 - y0), tx0:tx0 + (x1 - x0)]
            region = img[y0:y1, x0:x1]
            region[inside] = tex[inside]
            labels[y0:y1, x0:x1][inside] = k

        if pc1 > pc0:
            labels[:, pc0:pc1] = -1
            img[:, pc0:pc1] = bg[:, pc0:pc1]

        # Per-object truth.
        ids, boxes, fulls, fracs, hid, hid_boxes = [], [], [], [], [], []
        for k in sorted(shapes):
            _, _, x0, x1, y0, y1 = geo[k]
            inside = shapes[k]
            rows, cols = np.flatnonzero(inside.any(1)), np.flatnonzero(inside.any(0))
            full = [x0 + cols[0], y0 + rows[0], x0 + cols[-1] + 1, y0 + rows[-1] + 1]
            vis = labels[y0:y1, x0:x1] == k
            n_vis = int(np.count_nonzero(vis))
            if n_vis == 0:
                hid.append(k)
                hid_boxes.append(full)
                continue
            rows, cols = np.flatnonzero(vis.any(1)), np.flatnonzero(vis.any(0))
            ids.append(k)
            boxes.append([x0 + cols[0], y0 + rows[0], x0 + cols[-1] + 1, y0 + rows[-1] + 1])
            fulls.append(full)
            fracs.append(n_vis / int(np.count_nonzero(inside)))

        g = self.gain(index)
        if self._noise_bank is not None:
            j, dy, dx = self._noise_pick[index]
            img = cv2.scaleAdd(img, g, self._noise_bank[j, dy:dy + H, dx:dx + W])
        elif g != 1.0:
            img *= g
        image = cv2.convertScaleAbs(cv2.max(img, 0.0))  # rounds and saturates
        mask = labels >= 0
        if factor is not None:
            thr = 1.0 - _SHADOW_TRUTH_FRACTION * (1.0 - c.shadow_strength)
            shadow = (factor <= thr) & ~mask
        else:
            shadow = np.zeros((H, W), bool)

        def box_array(b: list) -> np.ndarray:
            return np.asarray(b, np.float32).reshape(-1, 4)

        truth = FrameTruth(
            index=index,
            mask=mask,
            shadow=shadow,
            boxes=box_array(boxes),
            ids=np.asarray(ids, np.int32),
            background=cv2.convertScaleAbs(bg, alpha=g),
            labels=labels,
            full_boxes=box_array(fulls),
            visible_fraction=np.asarray(fracs, np.float32),
            hidden_ids=np.asarray(hid, np.int32),
            hidden_boxes=box_array(hid_boxes),
            gain=g,
            offset=(ox, oy),
        )
        return image, truth

    def __iter__(self) -> Iterator[tuple[Frame, FrameTruth]]:
        for i in range(self.config.n_frames):
            image, truth = self.render(i)
            yield Frame(image, i, i / self.fps), truth

    def frames(self) -> Iterator[Frame]:
        """Iterate over the frames only (a frame source for pipelines and the demo)."""
        for frame, _ in self:
            yield frame


def _plane_wave(phase: float, kx: float, x: np.ndarray, ky: float, y: np.ndarray) -> np.ndarray:
    """``sin(phase + kx x + ky y)`` on the grid ``y[:, None], x[None, :]`` (float32)."""
    ax, ay = phase + kx * x, ky * y
    return (np.outer(np.cos(ay), np.sin(ax)) + np.outer(np.sin(ay), np.cos(ax))).astype(np.float32)
