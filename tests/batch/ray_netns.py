"""A real two-node Ray cluster inside a loopback-only network namespace, for tests.

``run_in_ray_cluster(script)`` runs ONE subprocess::

    unshare --net --pid --fork --kill-child --mount-proc bash -c '<prelude>; <script>'

The prelude brings ``lo`` up, starts a head node and a second node on 127.0.0.1
(``ray start``, one CPU each), exports ``RAY_ADDRESS`` and runs ``script`` (bash);
a bash ``EXIT`` trap runs ``ray stop --force`` whatever the script does.

Why a PID (and mount, for ``/proc``) namespace as well as the network one:

* the namespace has nothing but ``lo``, so no Ray traffic can leave loopback, and
  every port is free in it (a fixed port plan cannot clash with this machine's);
* ``ray stop`` and ``ray.init()`` find Ray processes by scanning the process table,
  so without a PID namespace ``ray stop --force`` would also kill every other Ray
  cluster on the machine (another test's, a developer's);
* the script's bash is PID 1 of the namespace: when it exits, the kernel kills
  whatever is left in it, and ``--kill-child`` makes that happen as well when
  ``unshare`` itself is killed (``subprocess`` timeout), so no Ray process
  outlives the call even if the trap never runs.

Ray 2.61 turns token authentication on by default: each call makes a fresh token
(``RAY_AUTH_TOKEN``, inherited by the nodes and by the script's drivers). Ray also turns
``--node-ip-address=127.0.0.1`` into "a remotely reachable IP" found by resolving the
hostname, so the namespace gets its own /etc/hosts (a bind mount, private to its mount
namespace) that maps the hostname to 127.0.0.1.
"""

from __future__ import annotations

import functools
import json
import os
import secrets
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: custom resources of the two nodes: ``.options(resources={HEAD_RESOURCE: 0.01})``
#: pins a task to a node as well as NodeAffinitySchedulingStrategy does
HEAD_RESOURCE = "netns_head"
WORKER_RESOURCE = "netns_worker"

#: the GCS port of the head (any port is free inside the namespace)
GCS_PORT = 6379
OBJECT_STORE_BYTES = 100 * 1024 * 1024  # per node; Ray's minimum is 75 MiB

# Ray's session folder name plus ``/sockets/plasma_store.1``; AF_UNIX paths stop at 107 bytes
_SOCKET_SUFFIX = len("/ray/session_2026-01-01_00-00-00_000000_1234567/sockets/plasma_store.1")
_SOCKET_LIMIT = 107

# Components with a fixed default port get their own one per node, below the kernel's
# ephemeral range (32768+) where the ports picked by "0" (random) land:
# the dashboard agent's HTTP port (default 52365 on every node: the second node's agent
# retries for ~3.5 s and then runs without it) and the worker ports (default 10002-19999
# on every node).
_NODE_PORTS = (
    {"dashboard-agent-listen-port": 20100, "min-worker-port": 10002, "max-worker-port": 10999},
    {"dashboard-agent-listen-port": 20101, "min-worker-port": 11000, "max-worker-port": 11999},
)


class RayRun(subprocess.CompletedProcess):
    """``subprocess.CompletedProcess`` plus ``temp_dir``: the Ray temp dir as it appears on
    the Ray processes' command lines (look for it in /proc/*/cmdline to find survivors)."""

    def __init__(self, done: subprocess.CompletedProcess, temp_dir: str):
        super().__init__(done.args, done.returncode, done.stdout, done.stderr)
        self.temp_dir = temp_dir


def ray_executable() -> str | None:
    """The ``ray`` command of this interpreter's environment (else the one on PATH)."""
    here = Path(sys.executable).parent / "ray"
    return str(here) if here.is_file() else shutil.which("ray")


def _unshare_cmd() -> list[str]:
    return ["unshare", "--net", "--pid", "--fork", "--kill-child", "--mount-proc"]


@functools.cache
def ray_cluster_available() -> tuple[bool, str]:
    """(True, "") when a cluster can be started here, else (False, the reason to skip)."""
    for tool in ("unshare", "ip", "bash"):
        if shutil.which(tool) is None:
            return False, f"`{tool}` is not installed"
    try:
        import ray  # noqa: F401
    except ImportError as e:
        return False, f"ray is not importable: {e}"
    if ray_executable() is None:
        return False, "the `ray` command is not installed"
    # root or CAP_SYS_ADMIN, and a kernel/container that allows the namespaces: just try it
    try:
        probe = subprocess.run([*_unshare_cmd(), "ip", "link", "set", "lo", "up"],
                               capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as e:
        return False, f"unshare failed: {e}"
    if probe.returncode != 0:
        why = (probe.stderr.strip().splitlines() or ["?"])[-1]
        return False, f"cannot make a loopback-only namespace (needs root or CAP_SYS_ADMIN): {why}"
    return True, ""


def _node_flags(i: int) -> str:
    return " ".join(f"--{k}={v}" for k, v in _NODE_PORTS[i].items())


def _prelude(ray: str, base: str, temp: str, port: int, plasma_dir: str | None) -> str:
    """bash that starts the two nodes (their output goes to stderr) and exports RAY_ADDRESS."""
    q = shlex.quote
    common = (f"--node-ip-address=127.0.0.1 --num-cpus=1 --num-gpus=0 "
              f"--object-store-memory={OBJECT_STORE_BYTES} --temp-dir={q(temp)} "
              "--disable-usage-stats --log-style=record --log-color=false")
    if plasma_dir:
        common += f" --plasma-directory={q(plasma_dir)}"
    head = (f"{q(ray)} start --head --port={port} {common} {_node_flags(0)} "
            "--include-dashboard=false --dashboard-host=127.0.0.1 "
            f"--resources={q(json.dumps({HEAD_RESOURCE: 1}))}")
    # one log monitor per host: both nodes write into the same session folder, which
    # each monitor would publish whole (every worker line twice in the driver)
    worker = (f"{q(ray)} start --address=127.0.0.1:{port} {common} {_node_flags(1)} "
              "--include-log-monitor=false "
              f"--resources={q(json.dumps({WORKER_RESOURCE: 1}))}")
    hosts = q(f"{base}/hosts")
    return "\n".join([
        "unset RAY_ADDRESS",
        f"trap 'rc=$?; trap - EXIT; {q(ray)} stop --force >/dev/null 2>&1; exit $rc' EXIT",
        "ip link set lo up || exit 90",
        # Ray replaces --node-ip-address=127.0.0.1 by "a remotely reachable IP": with no
        # route out it falls back to resolving the hostname, which /etc/hosts may map to an
        # address this namespace lacks (ray start then waits for ever on the GCS). This
        # mount namespace's own /etc/hosts maps the hostname to 127.0.0.1.
        f"printf '127.0.0.1 localhost %s\\n::1 localhost ip6-localhost\\n' \"$(hostname)\" > {hosts}"
        f" && mount --bind {hosts} /etc/hosts"
        " || echo 'ray_netns: could not bind-mount /etc/hosts' >&2",
        f"{head} 1>&2 || {{ echo 'ray_netns: the head node did not start' >&2; exit 91; }}",
        f"{worker} 1>&2 || {{ echo 'ray_netns: the second node did not start' >&2; exit 92; }}",
        f"export RAY_ADDRESS=127.0.0.1:{port} RAY_NETNS_TEMP_DIR={q(temp)}",
        "",
    ])


class RayTimeout(subprocess.TimeoutExpired):
    """``subprocess.TimeoutExpired`` (text output) whose message ends with the stderr tail."""

    def __str__(self) -> str:
        tail = "\n".join((self.stderr or "").splitlines()[-25:])
        return f"the Ray cluster script ran past {self.timeout} s; its stderr ended:\n{tail}"


def run_in_ray_cluster(script: str, *, timeout: float = 300, env: dict | None = None,
                       cwd=None, temp_dir: str | os.PathLike | None = None,
                       port: int = GCS_PORT) -> RayRun:
    """Run the bash ``script`` against a fresh two-node Ray cluster in a loopback-only
    network namespace; return its CompletedProcess (text stdout/stderr, captured).

    In the script ``RAY_ADDRESS`` is ``127.0.0.1:<port>`` (``ray.init()`` connects to it),
    ``python`` and ``ray`` are this interpreter's, and both nodes are alive; the nodes
    have one CPU each and the custom resources ``HEAD_RESOURCE`` / ``WORKER_RESOURCE``.
    ``RAY_NETNS_TEMP_DIR`` is Ray's temp dir. ``ray start`` output goes to stderr, so
    stdout is the script's. Exit status: the script's; 90-92 if the namespace or a node
    did not come up.

    ``env``: variables added to ``os.environ``. ``temp_dir``: where Ray's session folder
    (logs) goes, e.g. a pytest ``tmp_path / "ray"``; when it is too long for Ray's Unix
    sockets the nodes are given a short link to it in /tmp. Without it a throwaway folder
    in /tmp is used and removed. After ``timeout`` seconds: ``RayTimeout`` (a
    ``subprocess.TimeoutExpired``), with the namespace's processes all killed.
    """
    ok, why = ray_cluster_available()
    if not ok:
        raise RuntimeError(why)
    ray = ray_executable()
    made: list[Path] = []  # what to remove afterwards (a link, a throwaway folder)
    if temp_dir is None:
        base = Path(tempfile.mkdtemp(prefix="rayns-", dir="/tmp"))
        made.append(base)
    else:
        base = Path(temp_dir).absolute()
        base.mkdir(parents=True, exist_ok=True)
        if len(str(base)) + _SOCKET_SUFFIX > _SOCKET_LIMIT:
            link = Path(tempfile.mkdtemp(prefix="rayns-", dir="/tmp"))
            made.append(link)
            (link / "t").symlink_to(base, target_is_directory=True)
            base = link / "t"
    temp = base / "ray"  # Ray's temp dir (--temp-dir): session folders, logs, sockets
    # /dev/shm too small for two object stores: put them on disk (Ray would warn and fall back)
    need = 2 * OBJECT_STORE_BYTES * 1.2
    try:
        shm_free = shutil.disk_usage("/dev/shm").free
    except OSError:
        shm_free = 0
    plasma_dir = None if shm_free >= need else str(temp)

    full_env = {**os.environ, **(env or {})}
    full_env.update({
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{full_env.get('PATH', '')}",
        "RAY_USAGE_STATS_ENABLED": "0",
        "RAY_AUTH_TOKEN": secrets.token_hex(32),
        # Ray's default temp dir: `ray start` writes, `ray stop` deletes ray_current_cluster
        # there, which would otherwise be this machine's /tmp/ray (shared with the host)
        "RAY_TMPDIR": str(base),
        "PYTHONUNBUFFERED": "1",
    })
    if plasma_dir:
        full_env["RAY_OBJECT_STORE_ALLOW_SLOW_STORAGE"] = "1"
    full_env.pop("RAY_AUTH_TOKEN_PATH", None)
    prelude = _prelude(ray, str(base), str(temp), port, plasma_dir)
    cmd = [*_unshare_cmd(), "bash", "-c", prelude + script]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              env=full_env, cwd=cwd)
    except subprocess.TimeoutExpired as e:
        def text(b):
            return b.decode(errors="replace") if isinstance(b, bytes) else (b or "")
        raise RayTimeout(cmd, timeout, text(e.stdout), text(e.stderr)) from None
    finally:
        latest = base.resolve() / "ray" / "session_latest"
        if made and latest.is_symlink():  # it points through the link removed below
            target = Path(os.readlink(latest)).name
            latest.unlink()
            latest.symlink_to(target)
        for path in made:
            shutil.rmtree(path, ignore_errors=True)
    return RayRun(done, str(temp))
