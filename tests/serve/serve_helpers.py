"""Dashboard test helpers: a site on the synthetic street, its truth, polling, IoU."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from livetrack.config import load_config, parse_config
from livetrack.serve.site import Site
from livetrack.synth import SyntheticScene

#: the street script the example deployment plays (livetrack.scenarios); 500 frames, looped
STREET = "synth:scenario=street,n_frames=500,seed=0"
STREET_FRAMES = 500


def wait_for(check: Callable[[], Any], timeout: float = 60.0, what: str = "condition") -> Any:
    """Poll ``check`` until it returns something truthy (an upper bound, not a speed test)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def make_site(tmp_path: Path, *, speed: float = 0.0, cameras: list[dict] | None = None,
              example: bool = True) -> Site:
    """A site written to ``tmp_path/site.toml`` and read back, as ``livetrack serve --config``."""
    import tomli_w

    from livetrack.config import dump_config, example_config_path

    if example:
        deployment = load_config(example_config_path())
        doc = dump_config(deployment)
        doc["camera"][0]["source"] = STREET
    else:
        doc = {"camera": []}
    doc["camera"].extend(cameras or [])
    doc["output"] = {"folder": str(tmp_path / "out"), "db": "events.sqlite"}
    path = tmp_path / "site.toml"
    path.write_text(tomli_w.dumps(doc))
    deployment = parse_config(__import__("tomllib").loads(path.read_text()), str(path))
    folder = tmp_path / "out"
    return Site(deployment.cameras, folder, store=deployment.output.db_target(folder),
                save_path=path, output=deployment.output, speed=speed)


class StreetTruth:
    """Ground-truth boxes of the street script by (looped) frame index."""

    def __init__(self) -> None:
        self.scene = SyntheticScene(scenario="street", n_frames=STREET_FRAMES, seed=0)
        self._cache: dict[int, Any] = {}

    def boxes(self, frame: int) -> dict[int, np.ndarray]:
        i = frame % STREET_FRAMES
        if i not in self._cache:
            _, truth = self.scene.render(i)
            self._cache[i] = {int(k): np.asarray(b, np.float64)
                              for k, b in zip(truth.ids, truth.boxes, strict=True)}
        return self._cache[i]


def iou(a: Any, b: Any) -> float:
    """Intersection over union of two ``xyxy`` boxes."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    if w <= 0 or h <= 0:
        return 0.0
    inter = w * h
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)
