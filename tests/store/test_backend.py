"""Tests of livetrack.store.backend: targets, and every error a user can meet, in one line each."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import livetrack
from livetrack.errors import ConfigError, OutputError
from livetrack.store import open_store
from livetrack.store.backend import parse_target
from livetrack.types import Event

SRC = Path(livetrack.__file__).resolve().parents[1]


def _one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg and msg.strip() == msg
    return msg


def test_paths_and_urls_name_their_backend(tmp_path):
    assert parse_target(tmp_path / "a.sqlite").path == tmp_path / "a.sqlite"
    assert parse_target(str(tmp_path)).path == tmp_path / "events.sqlite"  # a folder: its file
    assert parse_target(f"sqlite:///{tmp_path}/b.sqlite").path == tmp_path / "b.sqlite"
    assert parse_target("sqlite:///rel/c.sqlite").path == Path("rel/c.sqlite")
    for url in ("postgresql://u@h:5433/db", "postgres://u@h:5433/db",
                "postgresql+psycopg://u@h:5433/db"):
        t = parse_target(url)
        assert (t.backend, t.url.drivername, t.url.port, t.url.database) == (
            "postgresql", "postgresql+psycopg", 5433, "db")
    t = parse_target("postgresql://cam:hunter2@10.0.0.5/events")
    assert "hunter2" not in t.label and t.label == "postgresql://cam:***@10.0.0.5/events"


@pytest.mark.parametrize("target, words", [
    ("mysql://u:pw@h/db", ["unknown scheme 'mysql'", "sqlite:///path", "postgresql://"]),
    ("postgresql+psycopg2://u:pw@h/db", ["psycopg2", "postgresql://"]),
    ("sqlite://", ["names no file"]),
    ("sqlite:///:memory:", ["in-memory"]),
    ("", ["empty"]),
])
def test_wrong_url_is_one_config_error_line(target, words):
    with pytest.raises(ConfigError) as exc:
        open_store(target)
    msg = _one_line(exc)
    for w in words:
        assert w in msg
    assert ":pw@" not in msg  # passwords never appear


def test_unreachable_postgresql_names_the_url_masked_and_how_to_check():
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(OutputError) as exc:
        open_store(f"postgresql://cam:s3cret@127.0.0.1:{port}/events")
    msg = _one_line(exc)
    assert f"postgresql://cam:***@127.0.0.1:{port}/events" in msg
    assert "s3cret" not in msg
    assert "cannot reach the PostgreSQL server" in msg
    assert f"pg_isready -h 127.0.0.1 -p {port}" in msg


def test_missing_database_on_a_running_server_is_one_line(postgres_server):
    with pytest.raises(OutputError) as exc:
        open_store(postgres_server.database_url("no_such_db"))
    msg = _one_line(exc)
    assert "no_such_db" in msg and postgres_server.password not in msg
    assert "does not exist" in msg and "createdb -h 127.0.0.1" in msg


def test_wrong_password_is_one_line_without_it(postgres_server):
    url = postgres_server.url.replace(postgres_server.password, "not-the-password")
    with pytest.raises(OutputError) as exc:
        open_store(url)
    msg = _one_line(exc)
    assert "refused the login" in msg and "not-the-password" not in msg and ":***@" in msg


def test_a_file_that_is_not_sqlite_is_refused_and_left_alone(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("these are my notes, not a database\n")
    with pytest.raises(ConfigError) as exc:
        open_store(path)
    msg = _one_line(exc)
    assert str(path) in msg and "not a SQLite database" in msg
    assert path.read_text() == "these are my notes, not a database\n"


def test_missing_file_is_not_created_when_reading(tmp_path):
    path = tmp_path / "none" / "events.sqlite"
    with pytest.raises(ConfigError) as exc:
        open_store(path, create=False)
    assert "no such event store file" in _one_line(exc)
    assert not path.exists() and not path.parent.exists()


def test_folder_that_cannot_be_made_is_an_output_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError) as exc:
        open_store(blocker / "sub" / "events.sqlite")
    assert "cannot create the event store's folder" in _one_line(exc)


# Root bypasses file modes, so as root the child drops to ``nobody`` before it opens the
# store; it first opens a scratch store as root, so that every module it needs is loaded
# (the interpreter may live where ``nobody`` cannot read, such as /root/.pyenv).
_CHILD = """
import os, pwd, sys
from livetrack.errors import LivetrackError
from livetrack.store import open_store
from livetrack.types import Event

scratch, target = sys.argv[1], sys.argv[2]
with open_store(scratch) as s:
    s.add([Event("line_cross", 1, 0.0, 1)], times=0.0)
if os.geteuid() == 0:
    user = pwd.getpwnam("nobody")
    os.setgroups([])
    os.setgid(user.pw_gid)
    os.setuid(user.pw_uid)
try:
    with open_store(target) as s:
        s.add([Event("line_cross", 2, 0.0, 1)], times=0.0)
except LivetrackError as exc:
    print(type(exc).__name__, exc)
else:
    print("opened")
"""


def _unprivileged(target: Path, scratch: Path) -> subprocess.CompletedProcess:
    """Open ``target`` for writing in a child without write permission where modes say so."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(SRC), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", _CHILD, str(scratch), str(target)], env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def shared_dir():
    """A temporary folder that ``nobody`` may enter (pytest's tmp_path is its owner's only)."""
    path = Path(tempfile.mkdtemp(prefix="livetrack-store-test-"))
    path.chmod(0o755)
    yield path
    path.chmod(0o755)
    shutil.rmtree(path, ignore_errors=True)


def test_read_only_sqlite_file_is_one_output_error(shared_dir, tmp_path):
    path = shared_dir / "events.sqlite"
    with open_store(path) as store:
        store.add([Event("line_cross", 0, 0.0, 1)], times=0.0)
    before = path.read_bytes()
    path.chmod(0o444)
    shared_dir.chmod(0o555)
    proc = _unprivileged(path, tmp_path / "scratch.sqlite")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.strip()
    assert out.startswith("OutputError ") and "\n" not in out, out
    assert str(path) in out and "read-only" in out
    assert path.read_bytes() == before  # nothing committed was touched
    shared_dir.chmod(0o755)
    with open_store(path, create=False) as store:
        assert len(store.events()) == 1


def test_unwritable_sqlite_folder_is_one_output_error(shared_dir, tmp_path):
    shared_dir.chmod(0o555)
    path = shared_dir / "events.sqlite"
    proc = _unprivileged(path, tmp_path / "scratch.sqlite")
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.strip()
    assert out.startswith("OutputError ") and "\n" not in out, out
    assert str(path) in out and "writable" in out
    assert not path.exists()
