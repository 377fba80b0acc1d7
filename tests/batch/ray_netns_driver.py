"""The driver of the cluster smoke test, run inside the loopback-only two-node cluster.

``python ray_netns_driver.py RAY_TEMP_DIR`` prints one JSON line: the alive nodes, where a
task pinned to each node ran, this namespace's raylets and GCS (and whether their command
lines name ``RAY_TEMP_DIR``), and the namespace's network interfaces.
"""

from __future__ import annotations

import json
import os
import socket
import sys
from pathlib import Path


def main() -> None:
    import ray  # here, not at import: the test collection imports this file
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    ray.init(address=os.environ["RAY_ADDRESS"], log_to_driver=False)
    alive = [n for n in ray.nodes() if n["Alive"]]
    assert len(alive) == 2, alive

    @ray.remote(num_cpus=1)
    def where() -> dict:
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


if __name__ == "__main__":
    main()
