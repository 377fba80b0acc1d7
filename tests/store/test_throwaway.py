"""Tests of livetrack.store.throwaway: the test / benchmark PostgreSQL server stays on loopback."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess

import pytest

from livetrack.errors import ConfigError
from livetrack.store import throwaway


def test_server_listens_on_127_0_0_1_only_and_not_as_root(postgres_server):
    import psycopg

    with psycopg.connect(postgres_server.url) as conn:
        assert conn.execute("SHOW listen_addresses").fetchone()[0] == "127.0.0.1"
        assert int(conn.execute("SHOW port").fetchone()[0]) == postgres_server.port
        data_dir = conn.execute("SHOW data_directory").fetchone()[0]
    assert data_dir.startswith(str(postgres_server.root))
    if os.geteuid() == 0:  # initdb refuses root: the server runs as an unprivileged user
        assert os.stat(data_dir).st_uid != 0
    if shutil.which("ss"):
        out = subprocess.run(["ss", "-Hltn"], capture_output=True, text=True).stdout
        local = [line.split()[3] for line in out.splitlines()
                 if line.split()[3].endswith(f":{postgres_server.port}")]
        assert local == [f"127.0.0.1:{postgres_server.port}"], out


def test_password_is_required_over_tcp(postgres_server):
    import psycopg

    url = postgres_server.url.replace(postgres_server.password, "wrong")
    with pytest.raises(psycopg.OperationalError, match="password authentication failed"):
        psycopg.connect(url).close()


def test_close_stops_the_server_and_removes_its_folder():
    reason = throwaway.missing_reason()
    if reason:
        pytest.skip(reason)
    server = throwaway.ThrowawayPostgres()
    root, port = server.root, server.port
    server.close()
    server.close()  # idempotent
    assert not root.exists()
    with socket.socket() as s:
        assert s.connect_ex(("127.0.0.1", port)) != 0


def test_missing_postgresql_says_how_to_install_it(monkeypatch):
    monkeypatch.setattr(throwaway.glob, "glob", lambda pattern: [])
    monkeypatch.setattr(throwaway.shutil, "which", lambda name: None)
    reason = throwaway.missing_reason()
    assert reason is not None and "apt-get install postgresql" in reason
    with pytest.raises(ConfigError, match="apt-get install postgresql"):
        throwaway.ThrowawayPostgres()
