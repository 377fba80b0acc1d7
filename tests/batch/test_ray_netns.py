"""The loopback-only two-node Ray cluster of ``ray_netns``: both nodes alive, a task on
each, every node on 127.0.0.1, and nothing left running afterwards."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/ has no packages

from ray_netns import HEAD_RESOURCE, WORKER_RESOURCE, ray_cluster_available, run_in_ray_cluster  # noqa: E402,I001

_OK, _WHY = ray_cluster_available()
pytestmark = pytest.mark.skipif(not _OK, reason=_WHY)

_DRIVER = textwrap.dedent("""
    import json, os, socket
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    ray.init(address=os.environ["RAY_ADDRESS"], log_to_driver=False)
    alive = [n for n in ray.nodes() if n["Alive"]]
    assert len(alive) == 2, alive

    @ray.remote(num_cpus=1)
    def where():
        ctx = ray.get_runtime_context()
        return {"node_id": ctx.get_node_id(), "ip": ray.util.get_node_ip_address(),
                "pid": os.getpid()}

    refs = [where.options(scheduling_strategy=NodeAffinitySchedulingStrategy(
                node_id=n["NodeID"], soft=False)).remote() for n in alive]
    ran = ray.get(refs, timeout=120)
    print(json.dumps({
        "nodes": [{"id": n["NodeID"], "ip": n["NodeManagerAddress"],
                   "resources": sorted(n["Resources"])} for n in alive],
        "ran": ran,
        "interfaces": [name for _, name in socket.if_nameindex()],
    }))
""")


def _ray_pids(marker: str) -> list[str]:
    found = subprocess.run(["pgrep", "-f", marker], capture_output=True, text=True)
    return found.stdout.split()


def test_two_loopback_nodes_run_a_task_each_and_leave_nothing_behind(tmp_path):
    driver = tmp_path / "driver.py"
    driver.write_text(_DRIVER)
    start = time.monotonic()
    done = run_in_ray_cluster(f"python {shlex.quote(str(driver))}", temp_dir=tmp_path / "ray",
                              timeout=240)
    took = time.monotonic() - start
    assert done.returncode == 0, done.stderr[-4000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"two-node cluster, one task per node, teardown: {took:.1f} s")

    assert out["interfaces"] == ["lo"]  # the namespace has nothing but loopback
    assert len(out["nodes"]) == 2
    assert {n["ip"] for n in out["nodes"]} == {"127.0.0.1"}
    resources = [set(n["resources"]) for n in out["nodes"]]
    assert sum(HEAD_RESOURCE in r for r in resources) == 1
    assert sum(WORKER_RESOURCE in r for r in resources) == 1
    # one task on each node, each where it was pinned
    assert sorted(r["node_id"] for r in out["ran"]) == sorted(n["id"] for n in out["nodes"])
    assert {r["ip"] for r in out["ran"]} == {"127.0.0.1"}

    # nothing this call started is still running: no raylet, GCS, agent or worker
    assert "ray" in done.temp_dir and _ray_pids(done.temp_dir) == []
    assert not [p for p in _ray_pids("gcs_server|raylet") if _started_by(p, done.temp_dir)]


def _started_by(pid: str, marker: str) -> bool:
    try:
        return marker in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return False


def test_the_scripts_exit_status_comes_back_and_the_cluster_still_stops():
    done = run_in_ray_cluster('test "$RAY_ADDRESS" = 127.0.0.1:6379 && exit 7', timeout=120)
    assert done.returncode == 7, done.stderr[-4000:]
    assert _ray_pids(done.temp_dir) == []
