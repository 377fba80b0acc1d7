"""Tests of livetrack.apps.demo: the example deployment against the street scene's script."""

from __future__ import annotations

import pytest

from livetrack.apps.demo import run_demo
from livetrack.store import open_store


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return out, run_demo(out, progress=False)


def test_every_analytics_figure_matches_the_script(demo):
    _, report = demo
    assert report.analytics, "the street scenario answers the analytics truth"
    # line crossings by direction, zone entries, abandoned and removed objects: measured
    # equal to the script on scene seeds 0-3 (the seed changes textures and noise)
    mismatches = [(what, got, truth) for what, got, truth in report.analytics if got != truth]
    assert mismatches == []
    # tracks: measured 97.8 % of the moving actors' boxes and 0 identity switches, seeds 0-3
    assert report.coverage > 0.9 and report.id_switches <= 1 and report.objects == 5


def test_the_store_holds_what_the_log_holds_and_the_report_draws_it(demo, tmp_path):
    from livetrack.apps.report import write_report
    from livetrack.io.events import read_events

    out, report = demo
    logged = read_events(out / "street" / "events.jsonl")
    with open_store(report.db, create=False) as store:
        stored = store.events()
        crossings = store.events(kind="line_cross")
        assert store.cameras() == ["street"]
    assert len(stored) == len(logged) and len(crossings) == 4
    assert all(e.camera == "street" for e in stored)
    speeding = [e for e in stored if e.kind == "speeding" and e.phase == "start"]
    assert len(speeding) == 1 and speeding[0].data["speed_kmh"] > 45  # car_b at 54 km/h
    snaps = [e.snapshot for e in stored if e.snapshot]
    assert snaps and all((out / "street" / p).is_file() for p in snaps)
    r = write_report(report.db, tmp_path / "report", by="15min")
    names = sorted(p.rsplit("/", 1)[-1] for p in r.images)
    assert names == ["dwell.png", "heatmap_street.png", "lines.png", "speed.png", "zones.png"]
    assert "line_cross" in (tmp_path / "report" / "index.html").read_text()
