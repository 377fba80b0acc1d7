"""The loopback-only two-node Ray cluster of ``ray_netns``: both nodes alive, a task pinned
to each, every node on 127.0.0.1, the script's exit status back, nothing left running."""

from __future__ import annotations

import json
import sys
import textwrap
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/ has no packages

from ray_netns import HEAD_RESOURCE, WORKER_RESOURCE, ray_cluster_available, run_in_ray_cluster  # noqa: E402,I001

_OK, _WHY = ray_cluster_available()
pytestmark = pytest.mark.skipif(not _OK, reason=_WHY)

# runs inside the namespace; argv[1]: the Ray temp dir as the Ray processes were given it
_DRIVER = textwrap.dedent("""
    import json, os, socket, sys
    from pathlib import Path
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    ray.init(address=os.environ["RAY_ADDRESS"], log_to_driver=False)
    alive = [n for n in ray.nodes() if n["Alive"]]
    assert len(alive) == 2, alive

    @ray.remote(num_cpus=1)
    def where():
        return {"node_id": ray.get_runtime_context().get_node_id(),
                "ip": ray.util.get_node_ip_address(), "pid": os.getpid()}

    ran = ray.get([where.options(scheduling_strategy=NodeAffinitySchedulingStrategy(
        node_id=n["NodeID"], soft=False)).remote() for n in alive], timeout=120)

    daemons = {}  # this namespace's raylets and GCS, and whether they name the temp dir
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            name, cmd = (proc / "comm").read_text().strip(), (proc / "cmdline").read_bytes()
        except OSError:
            continue
        if name in ("raylet", "gcs_server"):
            daemons.setdefault(name, []).append(sys.argv[1].encode() in cmd)
    print(json.dumps({
        "nodes": [{"id": n["NodeID"], "ip": n["NodeManagerAddress"],
                   "resources": sorted(n["Resources"])} for n in alive],
        "ran": ran, "daemons": daemons,
        "interfaces": [name for _, name in socket.if_nameindex()],
    }))
""")


def _running_with(marker: str) -> list[str]:
    """Command lines of the processes (of this machine, any namespace) that mention ``marker``."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            cmd = (proc / "cmdline").read_bytes()
        except OSError:
            continue
        if marker.encode() in cmd:
            found.append(cmd.replace(b"\0", b" ").decode(errors="replace")[:200])
    return found


def test_two_loopback_nodes_run_a_task_each_and_leave_nothing_behind(tmp_path):
    driver = tmp_path / "driver.py"
    driver.write_text(_DRIVER)
    start = time.monotonic()
    # `exit 3` after a good run: the script's own exit status is what comes back
    done = run_in_ray_cluster('python "$DRIVER" "$RAY_NETNS_TEMP_DIR" && exit 3',
                              env={"DRIVER": str(driver)}, temp_dir=tmp_path / "ray",
                              timeout=240)
    took = time.monotonic() - start
    print(f"two-node cluster up, one task per node, torn down: {took:.1f} s")
    assert done.returncode == 3, done.stderr[-4000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])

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
    assert _running_with(done.temp_dir) == []

