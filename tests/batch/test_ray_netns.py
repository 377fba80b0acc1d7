"""The loopback-only two-node Ray cluster of ``ray_netns``: both nodes alive, a task pinned
to each, every node on 127.0.0.1, the script's exit status back, nothing left running.

The cluster is the session's (``ray_session`` in ``tests/conftest.py``), shared with the
batch and ``serve --ray`` tests; its smoke driver is ``ray_netns_driver.py``."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/ has no packages

from ray_netns import HEAD_RESOURCE, WORKER_RESOURCE  # noqa: E402


def test_two_loopback_nodes_run_a_task_each_and_leave_nothing_behind(ray_session,
                                                                     ray_driver_out):
    # the session script ends with `exit 3` after its drivers: its own exit status comes back
    out = json.loads((ray_driver_out("netns") / "seen.json").read_text().strip()
                     .splitlines()[-1])

    assert out["interfaces"] == ["lo"]  # the namespace has nothing but loopback
    assert len(out["nodes"]) == 2
    assert {n["ip"] for n in out["nodes"]} == {"127.0.0.1"}
    resources = [set(n["resources"]) for n in out["nodes"]]
    assert sorted(HEAD_RESOURCE in r for r in resources) == [False, True]
    assert sorted(WORKER_RESOURCE in r for r in resources) == [False, True]
    # one task on each node, each on the node it was pinned to
    assert sorted(r["node_id"] for r in out["ran"]) == sorted(n["id"] for n in out["nodes"])
    assert {r["ip"] for r in out["ran"]} == {"127.0.0.1"}

    # while it ran: two raylets and a GCS, all naming the call's temp dir...
    assert out["daemons"] == {"raylet": [True, True], "gcs_server": [True]}
    # ...and after it: nothing (raylet, GCS, agent, worker) that names it is still running
    assert ray_session["survivors"] == []
