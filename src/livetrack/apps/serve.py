"""``livetrack serve``: the live web dashboard over one or more cameras.

Builds a :class:`~livetrack.serve.site.Site` from the sources on the command
line and / or a deployment file (with neither, the packaged example
deployment: the synthetic street with zones, lines and a speed calibration,
so the dashboard works on a fresh machine), prints the URL and serves until
Ctrl-C.  Changes made in the browser are saved to the ``--config`` file, or to
``<out>/site.toml`` when the cameras did not come from one (the packaged
example is never written).  This module implements no paper.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from livetrack.config import (
    CameraConfig,
    Deployment,
    OutputConfig,
    example_config_path,
    load_config,
)
from livetrack.errors import ConfigError

#: output folder without a deployment file
DEFAULT_OUT = "livetrack_serve"


def camera_id_for(source: str, taken: set[str]) -> str:
    """A readable, unique camera id for a command-line source.

    >>> camera_id_for("videos/road cam.mp4", set()), camera_id_for("synth:seed=1", {"synth"})
    ('road_cam', 'synth2')
    """
    s = str(source)
    if s.startswith("synth"):
        base = "synth"
    elif "://" in s:
        base = re.sub(r"[^A-Za-z0-9_.-]+", "_", s.split("://", 1)[1].split("/")[0]) or "stream"
    elif s.strip().isdigit():
        base = f"camera{s.strip()}"
    else:
        base = Path(s.rstrip("/")).stem or "camera"
    base = re.sub(r"[^A-Za-z0-9_.-]+", "_", base).strip("_.") or "camera"
    name, n = base, 2
    while name in taken:
        name, n = f"{base}{n}", n + 1
    return name


def build_site(sources: list[str] | None = None, config: str | Path | None = None, *,
               out: str | Path | None = None, db: str | None = None, store: bool = True,
               speed: float = 1.0, detect_size: Any = None, ray: str | None = None) -> Any:
    """The :class:`~livetrack.serve.site.Site` ``livetrack serve`` runs.

    With ``ray`` (a cluster address) every camera runs as a Ray actor on some
    node of that cluster (:mod:`livetrack.serve.remote`).

    Raises
    ------
    ConfigError
        A bad deployment file, source list or option.
    """
    from livetrack.detect.scaled import parse_detect_size
    from livetrack.serve.site import Site

    if speed < 0:
        raise ConfigError(f"--speed {speed}: must be >= 0 (0 = as fast as possible)")
    size = parse_detect_size(detect_size)
    deployment: Deployment | None = None
    if config is not None:
        deployment = load_config(config)
    elif not sources:
        deployment = load_config(example_config_path())
    cameras: list[CameraConfig] = list(deployment.cameras) if deployment else []
    taken = {c.id for c in cameras}
    for src in sources or []:
        cid = camera_id_for(src, taken)
        taken.add(cid)
        cameras.append(CameraConfig(cid, str(src), where=f"camera[{len(cameras)}]"))
    if size is not None:
        import dataclasses

        cameras = [dataclasses.replace(c, detect_size=size) for c in cameras]
    output = deployment.output if deployment else OutputConfig(DEFAULT_OUT, "events.sqlite")
    folder = Path(out) if out is not None else Path(output.folder)
    target = None
    if store:
        target = db if db is not None else output.db_target(folder)
    save_path = Path(config) if config is not None else folder / "site.toml"
    folder.mkdir(parents=True, exist_ok=True)
    make_camera: Any = None
    if ray is not None:
        from livetrack.cluster import connect
        from livetrack.serve.remote import RemoteCamera

        connect(ray)
        make_camera = RemoteCamera
    extra = {"make_camera": make_camera} if make_camera is not None else {}
    return Site(cameras, folder, store=target, save_path=save_path, output=output, speed=speed,
                **extra)


def command(args: argparse.Namespace) -> int:
    """``livetrack serve``: print the URL and serve until Ctrl-C; 0 on a clean exit."""
    from livetrack.serve.app import create_app
    from livetrack.serve.runner import check_port, serve_forever
    from livetrack.serve.security import is_loopback, new_token

    if not 0 < args.port < 65536:
        raise ConfigError(f"--port {args.port}: must be in 1..65535")
    token = args.token
    if token is None and not is_loopback(args.host):
        token = new_token()
    check_port(args.host, args.port)
    site = build_site(args.sources, args.config, out=args.out, db=args.db,
                      store=not args.no_db, speed=args.speed, detect_size=args.detect_size,
                      ray=getattr(args, "ray", None))
    app = create_app(site, token=token)
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "::") else args.host
    url = f"http://{shown}:{args.port}/" + (f"?token={token}" if token else "")
    print(f"livetrack dashboard: {url}", flush=True)
    print(f"  cameras: {', '.join(site.cameras)}; store: {site.store or 'none'}; "
          f"settings saved to {site.save_path}", flush=True)
    if token and args.token is None:
        print(f"  listening on {args.host}: every request needs the token {token}", flush=True)
    print("  API: " + url.split("?")[0] + "docs   (Ctrl-C stops)", file=sys.stderr, flush=True)
    serve_forever(app, args.host, args.port)
    return 0
