"""Connecting to a Ray cluster, for ``livetrack batch --ray`` and ``livetrack serve --ray``.

One job: :func:`connect` joins this process to a running cluster as a driver,
with one clear line when Ray is missing or nobody answers.  Start a cluster
with ``ray start --head`` on one machine and ``ray start --address HEAD:PORT``
on the others (see the README).  This module implements no paper.
"""

from __future__ import annotations

from typing import Any

from livetrack.errors import ConfigError


def connect(address: str) -> Any:
    """Connect to the Ray cluster at ``address`` (``HOST:PORT`` or ``auto``); return ``ray``.

    Raises
    ------
    ConfigError
        When Ray is not installed, or no cluster answers at ``address``.
    """
    try:
        import ray
    except ImportError:
        raise ConfigError(f"--ray {address}: needs Ray; pip install 'livetrack[cluster]'") from None
    if ray.is_initialized():
        return ray
    try:
        ray.init(address=address, log_to_driver=False, logging_level="ERROR",
                 configure_logging=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ConfigError(f"--ray {address}: no Ray cluster answers ({first}); start one with "
                          "`ray start --head` and pass the address it prints") from None
    return ray
