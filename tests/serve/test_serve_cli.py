"""``livetrack serve`` as a command: the URL, the token off loopback, clear errors.

The non-loopback test binds ``0.0.0.0`` only inside a fresh network namespace
that has nothing but the loopback interface (``unshare -n``, as root), so it
never listens on this machine's real addresses.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap

import pytest

from livetrack.cli import main
from livetrack.serve.runner import free_port

_NETNS = os.geteuid() == 0 and shutil.which("unshare") and shutil.which("ip")

# run inside the namespace: serve on 0.0.0.0, then ask with and without the token
_INSIDE = textwrap.dedent("""
    import json, re, subprocess, sys, time, urllib.request, urllib.error
    port = int(sys.argv[1])
    proc = subprocess.Popen([sys.executable, "-m", "livetrack", "serve", "--host", "0.0.0.0",
                             "--port", str(port), "--no-db", "--out", sys.argv[2]],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = proc.stdout.readline()
    token = re.search(r"token=([A-Za-z0-9_-]+)", line).group(1)
    base = f"http://127.0.0.1:{port}"
    def status(path, headers=None):
        req = urllib.request.Request(base + path, headers=headers or {})
        for _ in range(100):
            try:
                return urllib.request.urlopen(req, timeout=5).status
            except urllib.error.HTTPError as e:
                return e.code
            except OSError:
                time.sleep(0.1)
        return -1
    out = {"line": line.strip(),
           "no_token": status("/api/cameras"),
           "page_no_token": status("/"),
           "wrong": status("/api/cameras?token=nope"),
           "query": status(f"/api/cameras?token={token}"),
           "bearer": status("/api/cameras", {"Authorization": f"Bearer {token}"})}
    proc.terminate()
    proc.wait(30)
    print(json.dumps(out))
""")


@pytest.mark.skipif(not _NETNS, reason="needs root and unshare/ip for a loopback-only namespace")
def test_bound_off_loopback_every_request_needs_the_printed_token(tmp_path):
    script = tmp_path / "inside.py"
    script.write_text(_INSIDE)
    cmd = ["unshare", "-n", "sh", "-c",
           f'ip link set lo up && exec "{sys.executable}" "{script}" 8080 "{tmp_path / "out"}"']
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    import json

    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert "?token=" in out["line"]
    assert out["no_token"] == 401 and out["page_no_token"] == 401 and out["wrong"] == 401
    assert out["query"] == 200 and out["bearer"] == 200


def test_a_port_in_use_is_one_clear_line_and_exit_2(tmp_path, capsys):
    import socket

    port = free_port()
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))
        s.listen()
        code = main(["serve", "--port", str(port), "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and f"--port {port}" in err[0] and "another" in err[0]


@pytest.mark.parametrize("argv, words", [
    (["serve", "--config", "nope.toml"], "nope.toml"),
    (["serve", "--speed", "-1"], "--speed"),
    (["serve", "--port", "0"], "--port"),
    (["serve", "--detect-size", "tiny"], "tiny"),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, capsys, argv, words):
    try:
        code = main([*argv, "--out", str(tmp_path)])
    except SystemExit as exc:  # refused by argparse (a value out of range): its one line
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and words in err[0]


def test_the_site_from_sources_and_the_example(tmp_path):
    from livetrack.apps.serve import build_site

    site = build_site(["synth:seed=1", "synth:seed=2"], out=tmp_path)
    assert list(site.cameras) == ["synth", "synth2"]
    assert site.save_path == tmp_path / "site.toml" and site.store.endswith("events.sqlite")
    example = build_site(out=tmp_path / "ex", store=False)
    assert list(example.cameras) == ["street"] and example.store is None
    # the packaged example is never overwritten: changes go to the output folder
    assert example.save_path == tmp_path / "ex" / "site.toml"
