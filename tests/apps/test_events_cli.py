"""Tests of ``livetrack events`` and ``livetrack counts`` (livetrack.apps.events) through the CLI."""

from __future__ import annotations

import csv
import io
import json

import pytest

from livetrack.cli import main
from livetrack.store import open_store, parse_time
from livetrack.types import Event

T0 = parse_time("2026-12-17T08:00")


def _db(target) -> str:
    with open_store(target) as store:
        store.add([Event("line_cross", 1, 0.04, 5, {"line": "gate", "direction": "in",
                                                     "class_id": 2, "score": 0.876,
                                                     "box": [1, 2, 3, 4]}, camera="north")],
                  times=T0 + 60)
        store.add([Event("line_cross", 9, 0.36, 6, {"line": "gate", "direction": "out",
                                                     "class_id": 0}, camera="north")],
                  times=T0 + 1000)
        store.add([Event("zone_enter", 30, 1.2, 7, {"zone": "door", "class_id": 0},
                         camera="south")], times=T0 + 3700)
    return str(target)


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_events_table_lists_every_event_oldest_first(tmp_path, capsys):
    db = _db(tmp_path / "events.sqlite")
    code, out, err = _run(capsys, "events", db)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split() == ["time", "(UTC)", "camera", "kind", "phase", "track", "class",
                                "zone", "line", "direction", "score", "frame"]
    assert lines[1].split() == ["2026-12-17T08:01:00.000Z", "north", "line_cross", "instant",
                                "5", "2", "-", "gate", "in", "0.876", "1"]
    assert [ln.split()[2] for ln in lines[1:]] == ["line_cross", "line_cross", "zone_enter"]


def test_events_filters_and_json_lines(tmp_path, capsys):
    db = _db(tmp_path / "events.sqlite")
    code, out, _ = _run(capsys, "events", db, "--kind", "line_cross", "--class", "0", "--json")
    assert code == 0
    (record,) = [json.loads(line) for line in out.splitlines()]
    assert (record["track_id"], record["direction"], record["time_utc"]) == (
        6, "out", "2026-12-17T08:16:40.000Z")
    assert record["data"] == {"line": "gate", "direction": "out", "class_id": 0}
    _, out, _ = _run(capsys, "events", db, "--since", "2026-12-17T08:10", "--until",
                     str(T0 + 3700), "--json")
    assert [json.loads(x)["frame"] for x in out.splitlines()] == [9]  # until is exclusive
    _, out, _ = _run(capsys, "events", db, "--since", "2026-12-17T09:00+01:00", "--limit", "1",
                     "--json")
    assert [json.loads(x)["frame"] for x in out.splitlines()] == [1]  # 08:00 UTC
    _, out, _ = _run(capsys, "events", db, "--camera", "south", "--zone", "door", "--json")
    assert [json.loads(x)["kind"] for x in out.splitlines()] == ["zone_enter"]
    _, out, _ = _run(capsys, "events", db, "--camera", "east")
    assert out == "no events match\n"


def test_events_csv_has_a_header_and_every_column(tmp_path, capsys):
    db = _db(tmp_path / "events.sqlite")
    code, out, _ = _run(capsys, "events", tmp_path.as_posix(), "--csv")  # the folder works too
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == 3 and db.endswith("events.sqlite")
    first = rows[0]
    assert (first["kind"], first["x1"], first["y2"], first["zone"], first["class_id"]) == (
        "line_cross", "1.0", "4.0", "", "2")
    assert json.loads(first["data"])["score"] == 0.876
    assert float(first["time"]) == T0 + 60 and first["time_utc"] == "2026-12-17T08:01:00.000Z"


def test_counts_table_and_csv(tmp_path, capsys):
    db = _db(tmp_path / "events.sqlite")
    code, out, _ = _run(capsys, "counts", db, "--by", "hour")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == ["bucket", "(UTC)", "kind", "phase", "zone", "line", "direction",
                                "class", "count"]
    assert [ln.split() for ln in lines[1:]] == [
        ["2026-12-17T08:00Z", "line_cross", "instant", "-", "gate", "in", "2", "1"],
        ["2026-12-17T08:00Z", "line_cross", "instant", "-", "gate", "out", "0", "1"],
        ["2026-12-17T09:00Z", "zone_enter", "start", "door", "-", "-", "0", "1"],
    ]
    _, out, _ = _run(capsys, "counts", db, "--by", "day", "--kind", "line_cross", "--csv")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert [(r["start_utc"], r["direction"], r["count"]) for r in rows] == [
        ("2026-12-17T00:00:00.000Z", "in", "1"), ("2026-12-17T00:00:00.000Z", "out", "1")]
    _, out, _ = _run(capsys, "counts", db, "--by", "15min", "--line", "gate", "--json")
    assert [json.loads(x)["start_utc"][11:16] for x in out.splitlines()] == ["08:00", "08:15"]


def test_postgresql_url_works_as_db(postgres_url, capsys):
    _db(postgres_url)
    code, out, _ = _run(capsys, "counts", postgres_url, "--by", "day", "--camera", "north")
    assert code == 0 and [ln.split()[-1] for ln in out.splitlines()[1:]] == ["1", "1"]
    code, out, _ = _run(capsys, "events", postgres_url, "--zone", "door", "--json")
    assert [json.loads(x)["camera"] for x in out.splitlines()] == ["south"]


@pytest.mark.parametrize("argv, words", [
    (["events", "{missing}"], ["no such event store file"]),
    (["counts", "{missing}", "--by", "hour"], ["no such event store file"]),
    (["events", "{db}", "--since", "last tuesday"], ["--since", "ISO 8601"]),
    (["events", "mysql://u:secret@h/db"], ["unknown scheme", "***"]),
])
def test_errors_are_one_line_and_exit_2(tmp_path, capsys, argv, words):
    missing = tmp_path / "nowhere" / "events.sqlite"
    db = _db(tmp_path / "events.sqlite")
    argv = [a.format(missing=missing, db=db) for a in argv]
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("livetrack: error: ") and err.count("\n") == 1
    for w in words:
        assert w in err
    assert "secret" not in err
    assert not missing.parent.exists()  # reading never creates a store


def test_counts_needs_a_bucket(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["counts", str(tmp_path / "e.sqlite")])
    assert exc.value.code == 2
    assert "--by" in capsys.readouterr().err
