"""``livetrack serve --ray``: two cameras as Ray actors on a real two-node cluster in a
loopback-only namespace, seen through the HTTP API and in Debian's chromium.

The driver (``ray_serve_driver.py``) runs inside the namespace; this test reads what it saw:
each camera on its own node (shown on the page), frames served from the actors, a setting
changed live and a bad one refused, and a camera actor SIGKILLed mid-stream that Ray restarts
with its changed settings and whose events continue after the last stored frame.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "batch"))  # tests/ has no packages

from ray_netns import ray_cluster_available  # noqa: E402,I001

_OK, _WHY = ray_cluster_available()
pytestmark = pytest.mark.skipif(not _OK, reason=_WHY)


@pytest.fixture(scope="module")
def seen(ray_driver_out) -> dict:
    """What ``ray_serve_driver.py`` saw on the session's cluster (``tests/conftest.py``)."""
    return json.loads((ray_driver_out("serve") / "result.json").read_text())


def test_each_camera_runs_on_its_own_node_and_serves_frames(seen) -> None:
    nodes = seen["nodes"]
    assert len({n["id"] for n in nodes.values()}) == 2
    assert all(n["ip"] == "127.0.0.1" and n["pid"] for n in nodes.values())
    for status, kind, size in seen["jpeg"].values():
        assert status == 200 and kind == "image/jpeg" and size > 1000
    if seen["page"] is not None:  # chromium installed: the grid says where each camera runs
        assert all(f"node 127.0.0.1/{n['id'][:6]}" in " ".join(seen["page"])
                   for n in nodes.values())


def test_settings_change_on_the_actor_and_bad_ones_are_refused(seen) -> None:
    assert seen["patch"] == [200, "mog2"]
    status, detail = seen["bad_patch"]
    assert status == 422 and "nope" in detail and "\n" not in detail


def test_a_killed_camera_actor_is_restarted_and_its_events_continue(seen) -> None:
    after = seen["after"]
    assert after["node"]["restarts"] == 1 and after["node"]["pid"] != seen["killed_pid"]
    assert after["method"] == "mog2"  # the restarted actor kept the live change
    assert seen["frames"]["after_restart"] > seen["frames"]["before_kill"]
    stored = seen["stored"]
    assert stored["events"] == stored["unique"] > 0  # nothing stored twice
    starts = stored["frames_increase"]
    assert starts == sorted(starts)  # frame numbers continue after the restart
