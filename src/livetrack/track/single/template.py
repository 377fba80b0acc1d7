"""Template-matching tracking with update policies and multi-scale search.

One job: find the target's appearance template in a search window around its last
position by normalised cross-correlation (``cv2.TM_CCOEFF_NORMED``) or normalised
sum of squared differences (``cv2.TM_SQDIFF_NORMED``), try a few scales around the
current one for size change, and keep the template up to date with one of three
policies from

- I. Matthews, T. Ishikawa, S. Baker, "The template update problem", IEEE TPAMI 26(6),
  2004:

``"fixed"``
    the first frame's template forever (no drift, no adaptation);
``"adaptive"``
    the template becomes the previous frame's match (blended with ``learning_rate``),
    which follows appearance change but accumulates the small localisation errors of
    every frame (drift);
``"drift_corrected"``
    adaptive, but each frame the first template is matched again (position and
    scale) in a small neighbourhood of the tracked position and, when it correlates
    well enough there, pins the position (Matthews et al., section 2.3, strategy 3:
    align with the current template, then correct the alignment with the first one).
    When the template no longer correlates with the first one (NCC below
    ``reanchor_threshold``) while the first template matches well (score above
    ``anchor_threshold``) at the tracked position or anywhere in the search window,
    the template has drifted away from a target that still looks as it did: the
    tracker is re-anchored, its template reset to the first one and its position to
    the first template's match.  Where the first template matches nowhere (a genuine
    appearance change) the policy behaves like ``"adaptive"``.

A confidence threshold gates the update: below ``update_threshold`` the template is
kept, and below ``lost_threshold`` the target is reported lost (``ok=False``), the
last good box is kept and the next search window is enlarged to find it again.

The search window is resampled (``cv2.warpAffine``) to the template's resolution, so
the template keeps one fixed pixel size and a scale change is a different sampling
step of the window.  Matching is weighted by an elliptical mask (``mask_floor``) so
that the background in the box corners counts less than the target in its centre.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from livetrack.errors import ConfigError
from livetrack.track.single.base import SingleTracker, TrackResult

__all__ = ["TemplateTracker", "sample_patch"]

_METHODS = {"ncc": cv2.TM_CCOEFF_NORMED, "ssd": cv2.TM_SQDIFF_NORMED}
_POLICIES = ("fixed", "adaptive", "drift_corrected")


def sample_patch(
    image: np.ndarray, cx: float, cy: float, step: float, width: int, height: int
) -> np.ndarray:
    """Resample a ``width`` x ``height`` patch centred at ``(cx, cy)`` with pixel ``step``.

    Output pixel ``(v, u)`` is the bilinear sample of ``image`` at the continuous point
    ``(cx + (u + 0.5 - width / 2) step, cy + (v + 0.5 - height / 2) step)`` (pixel
    centres at ``+0.5``); samples beyond the border replicate it.  Returns float32.
    """
    tx = cx + (0.5 - width / 2) * step - 0.5
    ty = cy + (0.5 - height / 2) * step - 0.5
    m = np.array([[step, 0.0, tx], [0.0, step, ty]], np.float64)
    out = cv2.warpAffine(
        image,
        m,
        (int(width), int(height)),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
    return out.astype(np.float32)


def _peak(response: np.ndarray, minimum: bool) -> tuple[float, float, float]:
    """Best location of a match response with parabolic sub-pixel refinement."""
    r = -response if minimum else response
    _, value, _, (u, v) = cv2.minMaxLoc(r)
    du = dv = 0.0
    h, w = r.shape
    if 0 < u < w - 1:
        a, b, c = r[v, u - 1], r[v, u], r[v, u + 1]
        den = a - 2 * b + c
        du = float(np.clip(0.5 * (a - c) / den, -0.5, 0.5)) if den < 0 else 0.0
    if 0 < v < h - 1:
        a, b, c = r[v - 1, u], r[v, u], r[v + 1, u]
        den = a - 2 * b + c
        dv = float(np.clip(0.5 * (a - c) / den, -0.5, 0.5)) if den < 0 else 0.0
    score = -value if minimum else value
    return u + du, v + dv, float(score)


class TemplateTracker(SingleTracker):
    """Template-matching tracker (NCC or SSD) with update policies (Matthews et al. 2004).

    Parameters
    ----------
    method : str
        ``"ncc"`` (``cv2.TM_CCOEFF_NORMED``, the default) or ``"ssd"``
        (``cv2.TM_SQDIFF_NORMED``; its confidence is ``1 - distance``).
    update : str
        Template update policy: ``"fixed"``, ``"adaptive"`` or ``"drift_corrected"``.
    learning_rate : float
        Adaptive policies: weight of the new match in the template,
        ``T <- (1 - a) T + a I(p)``; 1 replaces the template by the previous frame's match.
    search_factor : float
        Side of the search window in units of the target's side (>= 1).
    scales : sequence of float
        Relative sizes tried each frame (e.g. ``(0.95, 1, 1.05)``); ``(1,)`` keeps the size.
    scale_smoothing : float
        Fraction of the best scale's size change applied each frame.
    scale_penalty : float
        Multiplies the confidence of the non-unit scales so the size changes only on clear
        evidence (1 = no penalty).
    update_threshold : float
        Confidence below which the template is not updated.
    lost_threshold : float
        Confidence below which the target is reported lost (``ok=False``); the last good
        box is kept and the next search window is ``recovery_factor`` times larger.
    anchor_threshold : float
        ``drift_corrected``: match score of the first template needed to pin the position.
    reanchor_threshold : float
        ``drift_corrected``: on a pinned frame, an updated template whose NCC with the first
        template is below this has drifted and is reset to the first template.
    drift_radius : float
        ``drift_corrected``: how far (in template pixels) the first template may pull
        the position (Matthews et al.'s ``epsilon``).
    velocity_damping : float
        Fraction of the last displacement used to predict the search centre.
    recovery_factor : float
        Search-window enlargement after a lost frame (1 = none).
    max_template_side : int
        Templates larger than this (longest side, pixels) are matched at a reduced
        resolution, which bounds the cost per frame.
    color : bool
        Match the three BGR channels (True) or the gray image.
    mask_floor : float
        Matching weights ``max(floor, 1 - r^2)`` over the template (``r`` the normalised
        distance from its centre): the centre, where the target is, counts more than the
        corners, where the box holds background.  1 gives uniform weights (faster, no mask).
    """

    name = "ncc"
    param_ranges = {**SingleTracker.param_ranges, "search_factor": (1.0, 10.0), "recovery_factor": (1.0, 10.0),
                    "max_template_side": (4, 512)}

    def __init__(
        self,
        method: str = "ncc",
        update: str = "drift_corrected",
        learning_rate: float = 0.2,
        search_factor: float = 3.0,
        scales: Sequence[float] = (0.96, 1.0, 1.04),
        scale_smoothing: float = 0.5,
        scale_penalty: float = 0.97,
        update_threshold: float = 0.6,
        lost_threshold: float = 0.3,
        anchor_threshold: float = 0.6,
        reanchor_threshold: float = 0.5,
        drift_radius: float = 3.0,
        velocity_damping: float = 0.5,
        recovery_factor: float = 2.0,
        max_template_side: int = 48,
        color: bool = True,
        mask_floor: float = 0.2,
    ) -> None:
        super().__init__()
        if method not in _METHODS:
            raise ConfigError(f"ncc: method must be one of {', '.join(_METHODS)}, got {method!r}")
        if update not in _POLICIES:
            raise ConfigError(f"ncc: update must be one of {', '.join(_POLICIES)}, got {update!r}")
        scales = tuple(float(s) for s in scales)
        if not scales or any(not 0.5 <= s <= 2.0 for s in scales):
            raise ConfigError(
                f"ncc: scales must be a non-empty list of factors in [0.5, 2], got {scales}"
            )
        if search_factor < 1:
            raise ConfigError(f"ncc: search_factor must be >= 1, got {search_factor}")
        for label, value in (
            ("learning_rate", learning_rate),
            ("scale_smoothing", scale_smoothing),
            ("velocity_damping", velocity_damping),
            ("scale_penalty", scale_penalty),
        ):
            if not 0 <= value <= 1:
                raise ConfigError(f"ncc: {label} must be in [0, 1], got {value}")
        if not -1 <= lost_threshold <= update_threshold <= 1:
            raise ConfigError(
                f"ncc: need -1 <= lost_threshold <= update_threshold <= 1, got {lost_threshold}, "
                f"{update_threshold}"
            )
        if not 0 <= mask_floor <= 1:
            raise ConfigError(f"ncc: mask_floor must be in [0, 1], got {mask_floor}")
        if recovery_factor < 1 or drift_radius < 0 or max_template_side < 4:
            raise ConfigError(
                "ncc: need recovery_factor >= 1, drift_radius >= 0 and max_template_side >= 4"
            )
        self.method = method
        self.update_policy = update
        self.learning_rate = learning_rate
        self.search_factor = search_factor
        self.scales = scales
        self.scale_smoothing = scale_smoothing
        self.scale_penalty = scale_penalty
        self.update_threshold = update_threshold
        self.lost_threshold = lost_threshold
        self.anchor_threshold = anchor_threshold
        self.reanchor_threshold = reanchor_threshold
        self.drift_radius = drift_radius
        self.velocity_damping = velocity_damping
        self.recovery_factor = recovery_factor
        self.max_template_side = max_template_side
        self.color = color
        self.mask_floor = mask_floor
        #: how many times ``drift_corrected`` re-anchored the template to the first one
        self.reanchor_count = 0

    # ------------------------------------------------------------------ helpers
    def _prepare(self, image: np.ndarray) -> np.ndarray:
        if self.color or image.ndim == 2:
            return image
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)

    def _match(
        self,
        image: np.ndarray,
        template: np.ndarray,
        cx: float,
        cy: float,
        step: float,
        margin: tuple[int, int],
    ) -> tuple[float, float, float]:
        """Best match of ``template`` around ``(cx, cy)`` at pixel ``step``: centre and score.

        The window is the template plus ``margin`` (x, y) template pixels on every side.
        """
        th, tw = template.shape[:2]
        ww, wh = tw + 2 * margin[0], th + 2 * margin[1]
        window = sample_patch(image, cx, cy, step, ww, wh)
        mask = self._mask
        response = cv2.matchTemplate(window, template, _METHODS[self.method], mask=mask)
        # Flat (zero-variance) windows give NaN/inf under a mask: make them the worst match.
        response = np.nan_to_num(
            response, nan=-1.0 if self.method == "ncc" else 1.0, posinf=1.0, neginf=-1.0
        )
        u, v, score = _peak(response, minimum=self.method == "ssd")
        if self.method == "ssd":
            score = 1.0 + score  # _peak returned -distance
        mx = cx + (u + tw / 2 - ww / 2) * step
        my = cy + (v + th / 2 - wh / 2) * step
        return mx, my, float(score)

    def _box(self) -> np.ndarray:
        return np.array(
            [
                self._cx - self._w / 2,
                self._cy - self._h / 2,
                self._cx + self._w / 2,
                self._cy + self._h / 2,
            ],
            np.float32,
        )

    @staticmethod
    def _ncc(a: np.ndarray, b: np.ndarray) -> float:
        return float(cv2.matchTemplate(a, b, cv2.TM_CCOEFF_NORMED)[0, 0])

    # ------------------------------------------------------------------ interface
    def _init(self, image: np.ndarray, box: np.ndarray) -> None:
        img = self._prepare(image)
        x1, y1, x2, y2 = (float(t) for t in box)
        self._cx, self._cy = (x1 + x2) / 2, (y1 + y2) / 2
        self._w, self._h = x2 - x1, y2 - y1
        side = max(self._w, self._h)
        shrink = min(1.0, self.max_template_side / side)
        self._tw = max(3, int(round(self._w * shrink)))
        self._th = max(3, int(round(self._h * shrink)))
        self._template = sample_patch(
            img, self._cx, self._cy, self._w / self._tw, self._tw, self._th
        )
        self._first = self._template.copy()
        self._mask = None
        if self.mask_floor < 1:
            u = (np.arange(self._tw) + 0.5) / self._tw * 2 - 1
            v = (np.arange(self._th) + 0.5) / self._th * 2 - 1
            k = np.maximum(self.mask_floor, 1 - u[None, :] ** 2 - v[:, None] ** 2).astype(
                np.float32
            )
            self._mask = np.repeat(k[:, :, None], 3, axis=2) if self._template.ndim == 3 else k
        self._vx = self._vy = 0.0
        self._lost = 0
        self.reanchor_count = 0

    def _update(self, image: np.ndarray) -> TrackResult:
        img = self._prepare(image)
        step = self._w / self._tw
        factor = self.search_factor * (self.recovery_factor if self._lost else 1.0)
        margin = (
            int(np.ceil((factor - 1) * self._tw / 2)),
            int(np.ceil((factor - 1) * self._th / 2)),
        )
        px = self._cx + self.velocity_damping * self._vx
        py = self._cy + self.velocity_damping * self._vy
        best = None
        for s in self.scales:
            mx, my, score = self._match(img, self._template, px, py, step * s, margin)
            key = score * (1.0 if s == 1.0 else self.scale_penalty)
            if best is None or key > best[0]:
                best = (key, mx, my, score, s)
        _, mx, my, score, s = best
        confidence = float(np.clip(score, 0.0, 1.0))
        if score < self.lost_threshold:
            self._lost += 1
            self._vx = self._vy = 0.0
            return TrackResult(self._box(), confidence, False)
        self._lost = 0
        g = self.scale_smoothing
        w = self._w * (1 + g * (s - 1))
        h = self._h * (1 + g * (s - 1))
        step = w / self._tw
        anchored = reanchored = False
        if self.update_policy == "drift_corrected":
            # Correct position and scale with the first template (Matthews et al., 2.3).
            r = int(np.ceil(self.drift_radius))
            best1 = None
            for s1 in self.scales:
                cx1, cy1, score1 = self._match(img, self._first, mx, my, step * s1, (r, r))
                key = score1 * (1.0 if s1 == 1.0 else self.scale_penalty)
                if best1 is None or key > best1[0]:
                    best1 = (key, cx1, cy1, score1, s1)
            _, cx1, cy1, score1, s1 = best1
            anchored = score1 >= self.anchor_threshold and np.hypot(cx1 - mx, cy1 - my) <= (
                self.drift_radius * step + 1e-6
            )
            if anchored:
                mx, my = cx1, cy1
                w, h = w * (1 + g * (s1 - 1)), h * (1 + g * (s1 - 1))
                step = w / self._tw
            elif self._ncc(self._template, self._first) < self.reanchor_threshold:
                # The template has departed from the first one: if the first appearance
                # is back anywhere in the search window, it has drifted: re-anchor there.
                gx, gy, gscore = self._match(img, self._first, px, py, step, margin)
                if gscore >= self.anchor_threshold:
                    mx, my, reanchored = gx, gy, True
                    confidence = float(np.clip(gscore, 0.0, 1.0))
        self._vx, self._vy = mx - self._cx, my - self._cy
        self._cx, self._cy, self._w, self._h = mx, my, w, h
        if reanchored:
            self._template = self._first.copy()
            self.reanchor_count += 1
        elif self.update_policy != "fixed" and score >= self.update_threshold:
            patch = sample_patch(img, mx, my, step, self._tw, self._th)
            a = self.learning_rate
            candidate = (1 - a) * self._template + a * patch
            if (
                self.update_policy == "drift_corrected"
                and anchored
                and self._ncc(candidate, self._first) < self.reanchor_threshold
            ):
                self._template = self._first.copy()
                self.reanchor_count += 1
            else:
                self._template = candidate.astype(np.float32)
        return TrackResult(self._box(), confidence, True)
