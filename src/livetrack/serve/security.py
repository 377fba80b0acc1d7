"""Who may use the dashboard: a token off loopback, same-origin requests only, safe file paths.

One job: the guard in front of every HTTP request and WebSocket of
:mod:`livetrack.serve.app`.

- Bound to a loopback address the server needs no token (only this machine
  can reach it).  Bound anywhere else it requires one: ``Authorization:
  Bearer TOKEN``, ``?token=TOKEN`` or the ``livetrack_token`` cookie.
- A request that carries an ``Origin`` other than the server's own is refused
  (403): a page on another site cannot drive the API or open the WebSocket,
  even from a browser on this machine (the CSRF and cross-site WebSocket
  hijacking defences OWASP describes).
- :func:`safe_file` resolves a requested path inside one folder and refuses
  anything that leaves it (``..``, absolute paths, symbolic links out).

This module implements no paper.
"""

from __future__ import annotations

import ipaddress
import json
import secrets
from http.cookies import SimpleCookie
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

#: the cookie ``/?token=...`` sets
COOKIE = "livetrack_token"


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (``127.0.0.0/8``, ``::1``).

    >>> is_loopback("127.0.0.1"), is_loopback("localhost"), is_loopback("0.0.0.0")
    (True, True, False)
    """
    if host.strip("[]").lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def new_token() -> str:
    """A random URL-safe token (128 bits)."""
    return secrets.token_urlsafe(16)


def _headers(scope: dict[str, Any]) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}


def presented_token(scope: dict[str, Any]) -> str | None:
    """The token a request carries (header, query or cookie), or None."""
    headers = _headers(scope)
    auth = headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return auth[7:].strip()
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if query.get("token"):
        return query["token"][0]
    if "cookie" in headers:
        jar = SimpleCookie()
        try:
            jar.load(headers["cookie"])
        except Exception:  # noqa: BLE001 - a malformed cookie carries no token
            return None
        if COOKIE in jar:
            return jar[COOKIE].value
    return None


def same_origin(scope: dict[str, Any]) -> bool:
    """True when the request has no ``Origin`` or its host:port is the server's ``Host``."""
    headers = _headers(scope)
    origin = headers.get("origin")
    if not origin:
        return True
    host = headers.get("host", "")
    try:
        parts = urlsplit(origin)
    except ValueError:
        return False
    if not parts.hostname:
        return False
    port = parts.port or (443 if parts.scheme in ("https", "wss") else 80)
    want_host, _, want_port = host.rpartition(":") if ":" in host.split("]")[-1] else (host, "", "")
    want_port_n = int(want_port) if want_port.isdigit() else 80
    return (parts.hostname.lower() == want_host.strip("[]").lower() and port == want_port_n)


class Guard:
    """ASGI middleware: the origin check always, the token check when ``token`` is set."""

    def __init__(self, app: Any, token: str | None) -> None:
        self.app = app
        self.token = token

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        if not same_origin(scope):
            await self._refuse(scope, receive, send, 403,
                               "cross-origin request refused; open the dashboard from its own "
                               "address")
            return
        if self.token is not None:
            got = presented_token(scope)
            if got is None or not secrets.compare_digest(got, self.token):
                await self._refuse(scope, receive, send, 401,
                                   "a token is required: add ?token=TOKEN (printed by "
                                   "livetrack serve) or an Authorization: Bearer header")
                return
        await self.app(scope, receive, send)

    @staticmethod
    async def _refuse(scope: dict[str, Any], receive: Any, send: Any, status: int,
                      reason: str) -> None:
        body = json.dumps({"detail": reason}).encode()
        head = [(b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode())]
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            if "websocket.http.response" in scope.get("extensions", {}):
                await send({"type": "websocket.http.response.start", "status": status,
                            "headers": head})
                await send({"type": "websocket.http.response.body", "body": body})
            else:  # the server answers the handshake with 403
                await send({"type": "websocket.close", "code": 1008})
            return
        await send({"type": "http.response.start", "status": status, "headers": head})
        await send({"type": "http.response.body", "body": body})


def safe_file(root: Path, relative: str) -> Path | None:
    """``root / relative`` when it is an existing file inside ``root``; None otherwise.

    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "a.jpg").write_bytes(b"x")
    >>> safe_file(d, "a.jpg") == (d / "a.jpg").resolve(), safe_file(d, "../etc/passwd")
    (True, None)
    """
    if not relative or "\0" in relative:
        return None
    base = root.resolve()
    try:
        path = (base / relative).resolve()
    except (OSError, RuntimeError):
        return None
    if not path.is_relative_to(base) or not path.is_file():
        return None
    return path
