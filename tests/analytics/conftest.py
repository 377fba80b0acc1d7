"""Scripted track sequences for the analytics tests: exact boxes, states and timestamps."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pytest

from livetrack.types import TRACK_ENDED, Detections, Event, Frame, FrameResult, Tracks, TrackState


@dataclass
class Row:
    """One track in one scripted frame."""

    id: int
    box: Sequence[float]
    state: TrackState = TrackState.TRACKING
    cls: int = 0
    score: float = 0.9


@dataclass
class Script:
    """Runs analytics steps over scripted frames, as the pipeline does.

    ``frames[i]`` is the list of :class:`Row` (or of tuples of its fields) of frame i;
    ``ended[i]`` the ids that get a ``track_ended`` event in frame i.  Timestamps are
    ``i / fps`` unless ``times`` is given.
    """

    size: tuple[int, int] = (320, 240)
    fps: float = 25.0
    results: list[FrameResult] = field(default_factory=list)

    def result(
        self,
        index: int,
        rows: Sequence[Row | tuple],
        timestamp: float | None = None,
        ended: Sequence[int] = (),
    ) -> FrameResult:
        rows = [r if isinstance(r, Row) else Row(*r) for r in rows]
        image = np.zeros((self.size[1], self.size[0]), np.uint8)
        ts = index / self.fps if timestamp is None else timestamp
        if rows:
            tracks = Tracks(
                np.array([r.box for r in rows], np.float32),
                id=[r.id for r in rows],
                state=Tracks.codes([r.state for r in rows]),
                score=[r.score for r in rows],
                class_id=[r.cls for r in rows],
            )
        else:
            tracks = Tracks.empty()
        events = [Event(TRACK_ENDED, index, ts, tid, {}) for tid in ended]
        return FrameResult(Frame(image, index, ts), Detections.empty(), tracks, events)

    def run(
        self,
        steps: Sequence,
        frames: Sequence[Sequence[Row | tuple]],
        ended: dict[int, Sequence[int]] | None = None,
        times: Sequence[float] | None = None,
        finish: bool = True,
    ) -> list[Event]:
        """Every event the steps emit (the tracker's ``track_ended`` left out), finish included."""
        out: list[Event] = []
        ended = ended or {}
        for i, rows in enumerate(frames):
            res = self.result(i, rows, None if times is None else times[i], ended.get(i, ()))
            for step in steps:
                res.events.extend(step.update(res) or ())
            self.results.append(res)
            out.extend(e for e in res.events if e.kind != TRACK_ENDED)
        if finish:
            last = self.results[-1].frame if self.results else None
            for step in steps:
                out.extend(step.finish(last))
        return out


def box_at(x: float, y: float, w: float = 10.0, h: float = 20.0) -> list[float]:
    """A box whose bottom centre is ``(x, y)``."""
    return [x - w / 2, y - h, x + w / 2, y]


@pytest.fixture
def script() -> Script:
    return Script()


@pytest.fixture
def at() -> Callable[..., list[float]]:
    return box_at


@pytest.fixture(autouse=True, params=["numba", "numpy"])
def backend(request, monkeypatch) -> str:
    """Every analytics test runs on both backends: ``"auto"`` resolves to numpy when the
    kernels are hidden, to numba otherwise."""
    if request.param == "numpy":
        monkeypatch.setattr("livetrack.analytics.kernels.numba_kernels", lambda: None)
    else:
        pytest.importorskip("numba")
    return request.param
