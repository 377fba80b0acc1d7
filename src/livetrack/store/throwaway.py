"""A throwaway PostgreSQL server in a temporary folder, on 127.0.0.1 only: tests, benchmarks, demos.

:class:`ThrowawayPostgres` finds the server binaries of Debian's ``postgresql``
package (``/usr/lib/postgresql/*/bin/initdb`` and ``pg_ctl``, the newest
version; or ``initdb`` on ``PATH``), makes a cluster in a fresh temporary folder
with a random password for its superuser ``livetrack``, starts it listening on
127.0.0.1 at a free port (and on a Unix socket inside the folder, nowhere
else), and stops it and removes the folder on :meth:`~ThrowawayPostgres.close`.
initdb refuses to run as root, so as root the folder is handed to an
unprivileged system user (``postgres`` when the package made one, else
``nobody``) and the binaries run through ``runuser -u``.  ``fast=True`` turns
off ``fsync``, ``synchronous_commit`` and ``full_page_writes`` (tests: a crash of
the server loses the throwaway data, which nobody keeps); benchmarks keep the
durable defaults.  This module implements no paper.
"""

from __future__ import annotations

import glob
import os
import pwd
import re
import secrets
import shutil
import socket
import subprocess
import tempfile
import weakref
from pathlib import Path

from livetrack.errors import ConfigError, OutputError
from livetrack.io.files import Closeable

#: what to run when the binaries are missing (named in every "not installed" message)
INSTALL_HINT = "apt-get install postgresql"
_USER = "livetrack"


def find_postgres_bin() -> Path | None:
    """The folder holding ``initdb`` and ``pg_ctl`` (the newest Debian version first), or None."""
    found = []
    for initdb in glob.glob("/usr/lib/postgresql/*/bin/initdb"):
        version = Path(initdb).parent.parent.name
        key = tuple(int(p) for p in re.findall(r"\d+", version)) or (0,)
        found.append((key, Path(initdb).parent))
    if found:
        return max(found)[1]
    initdb = shutil.which("initdb")
    return Path(initdb).parent if initdb else None


def missing_reason() -> str | None:
    """Why no throwaway server can start here (binaries or ``runuser`` missing), or None."""
    if find_postgres_bin() is None:
        return f"PostgreSQL is not installed (no /usr/lib/postgresql/*/bin/initdb); {INSTALL_HINT}"
    if os.geteuid() == 0 and shutil.which("runuser") is None:
        return "running as root without runuser, so initdb cannot run as another user"
    return None


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _server_user() -> str | None:
    """The unprivileged user to run the server as when we are root; None when we are not."""
    if os.geteuid() != 0:
        return None
    for name in ("postgres", "nobody"):
        try:
            pwd.getpwnam(name)
        except KeyError:
            continue
        return name
    raise ConfigError(  # pragma: no cover - Debian always has nobody
        "running as root and neither a postgres nor a nobody user exists; create an "
        "unprivileged user (useradd --system postgres)"
    )


def _stop(pg_ctl: Path, data: Path, root: Path, user: str | None) -> None:
    if (data / "postmaster.pid").exists():
        cmd = [str(pg_ctl), "-D", str(data), "stop", "-m", "fast", "-w", "-t", "30"]
        if user is not None:
            cmd = ["runuser", "-u", user, "--", *cmd]
        subprocess.run(cmd, cwd=root, capture_output=True, timeout=60, check=False)
    shutil.rmtree(root, ignore_errors=True)


class ThrowawayPostgres(Closeable):
    """A PostgreSQL server of its own, on 127.0.0.1 and a private Unix socket; gone on close.

    Parameters
    ----------
    fast : bool
        No fsync, no synchronous commit, no full-page writes (for tests).
    timeout_s : float
        How long initdb and the start may take.

    Attributes
    ----------
    port : int
        The TCP port on 127.0.0.1.
    url : str
        ``postgresql://livetrack:PASSWORD@127.0.0.1:PORT/postgres``.
    version : str
        The server's major version (the binaries' folder name).
    root : Path
        The temporary folder (``data/``, ``socket/``, ``server.log``).

    Raises
    ------
    ConfigError
        When PostgreSQL is not installed (says ``apt-get install postgresql``).
    OutputError
        When initdb or the server start fails (the log's last line).

    Examples
    --------
    >>> with ThrowawayPostgres() as pg:  # doctest: +SKIP
    ...     url = pg.create_database("demo")
    """

    def __init__(self, *, fast: bool = True, timeout_s: float = 60.0) -> None:
        reason = missing_reason()
        if reason is not None:
            raise ConfigError(reason)
        bindir = find_postgres_bin()
        assert bindir is not None
        self.bindir = bindir
        self.version = bindir.parent.name
        self.user = _server_user()
        self.root = Path(tempfile.mkdtemp(prefix="livetrack-pg-"))
        self.data = self.root / "data"
        self.socket_dir = self.root / "socket"
        self.log = self.root / "server.log"
        self.password = secrets.token_hex(16)
        self.port = 0
        self._finalizer = weakref.finalize(self, _stop, bindir / "pg_ctl", self.data, self.root,
                                           self.user)
        try:
            self.socket_dir.mkdir()
            pwfile = self.root / "pw"
            pwfile.write_text(self.password + "\n")
            if self.user is not None:
                account = pwd.getpwnam(self.user)
                for p in (self.root, self.socket_dir, pwfile):
                    os.chown(p, account.pw_uid, account.pw_gid)
            self._run([self.bindir / "initdb", "-D", self.data, "-U", _USER, "--pwfile", pwfile,
                       "-A", "scram-sha-256", "--auth-local=trust", "-E", "UTF8",
                       "--locale=C", "--no-sync"], timeout_s, "initdb")
            pwfile.unlink()
            self._start(fast, timeout_s)
        except BaseException:
            self._finalizer()
            raise

    def _run(self, cmd: list, timeout_s: float, what: str) -> subprocess.CompletedProcess:
        argv = [str(c) for c in cmd]
        if self.user is not None:
            argv = ["runuser", "-u", self.user, "--", *argv]
        try:
            proc = subprocess.run(argv, cwd=self.root, capture_output=True, text=True,
                                  timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            raise OutputError(f"{what}: no answer within {timeout_s:g} s; see {self.log}") from None
        if proc.returncode != 0:
            lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()]
            raise OutputError(
                f"{what} of a throwaway PostgreSQL in {self.root} failed "
                f"({lines[-1].strip() if lines else f'exit code {proc.returncode}'})"
            )
        return proc

    def _start(self, fast: bool, timeout_s: float) -> None:
        options = [f"-c listen_addresses=127.0.0.1 -k {self.socket_dir}"]
        if fast:
            options.append("-c fsync=off -c synchronous_commit=off -c full_page_writes=off")
        last: OutputError | None = None
        for _ in range(3):  # a free port can be taken between the probe and the bind
            self.port = _free_port()
            try:
                self._run([self.bindir / "pg_ctl", "-D", self.data, "-l", self.log, "-w",
                           "-t", str(int(timeout_s)), "-o", " ".join([*options, f"-p {self.port}"]),
                           "start"], timeout_s + 10, "pg_ctl start")
                return
            except OutputError as exc:
                last = exc
                if "could not bind" not in self._log_text():
                    break
        raise OutputError(f"{last}; server log: {self._log_tail()}")

    def _log_text(self) -> str:
        try:
            return self.log.read_text(errors="replace")
        except OSError:
            return ""

    def _log_tail(self) -> str:
        lines = [ln for ln in self._log_text().splitlines() if ln.strip()]
        return lines[-1].strip() if lines else "(empty)"

    @property
    def url(self) -> str:
        """The superuser URL of the ``postgres`` database."""
        return self.database_url("postgres")

    def database_url(self, name: str) -> str:
        """The URL of database ``name`` on this server."""
        return f"postgresql://{_USER}:{self.password}@127.0.0.1:{self.port}/{name}"

    def create_database(self, name: str) -> str:
        """Create database ``name`` (lower-case letters, digits, ``_``) and return its URL."""
        if not re.fullmatch(r"[a-z_][a-z0-9_]{0,62}", name):
            raise ConfigError(f"database name {name!r}: use lower-case letters, digits and _")
        import psycopg

        with psycopg.connect(self.url, autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.database_url(name)

    def drop_database(self, name: str) -> None:
        """Drop database ``name`` (closing its connections)."""
        if not re.fullmatch(r"[a-z_][a-z0-9_]{0,62}", name):
            raise ConfigError(f"database name {name!r}: use lower-case letters, digits and _")
        import psycopg

        with psycopg.connect(self.url, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    def close(self) -> None:
        """Stop the server and remove its folder (idempotent)."""
        self._finalizer()


__all__ = ["INSTALL_HINT", "ThrowawayPostgres", "find_postgres_bin", "missing_reason"]
