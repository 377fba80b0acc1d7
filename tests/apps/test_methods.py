"""Tests of ``livetrack methods`` (livetrack.apps.methods) through the command line."""

from __future__ import annotations

import json

import pytest

from livetrack.apps.methods import format_records, method_records
from livetrack.catalog import FAMILIES
from livetrack.cli import main
from livetrack.errors import ConfigError
from livetrack.track.registry import TRACKERS


def _json(capsys, *argv: str) -> list[dict]:
    assert main(["methods", *argv, "--json"]) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_json_lists_every_registry_with_a_kind(capsys):
    records = _json(capsys)
    for kind, family in FAMILIES.items():
        mine = [r for r in records if r["kind"] == kind]
        assert [r["name"] for r in mine] == family.registry.names(), kind
        assert sum(r["default"] for r in mine) == (family.default is not None), kind
    assert [r["kind"] for r in records] == sorted(
        (r["kind"] for r in records), key=list(FAMILIES).index)  # grouped, in family order
    assert set(records[0]) == {"kind", "name", "summary", "default", "parameters"}
    assert set(records[0]["parameters"][0]) == {"name", "default", "type", "doc"}


@pytest.mark.parametrize("kind", list(FAMILIES))
def test_kind_keeps_one_family(kind, capsys):
    family = FAMILIES[kind]
    assert [r["name"] for r in _json(capsys, "--kind", kind)] == family.registry.names()
    assert main(["methods", "--kind", kind]) == 0
    out = capsys.readouterr().out
    headings = [line for line in out.splitlines() if line and not line.startswith(" ")]
    assert headings == [f"{family.title}  (--kind {kind}; used by {family.options})"]
    for name in family.registry.names():
        star = "  (default)" if name == family.default else ""
        assert f"\n  {name}{star}: {family.registry.summary(name)}\n" in out


def test_listing_has_every_heading_and_marks_the_defaults(capsys):
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    for family in FAMILIES.values():
        assert f"{family.title}  (--kind {family.kind};" in out
    assert out.count("(default)") == sum(f.default is not None for f in FAMILIES.values())
    assert "  kalman  (default): " in out and "  dcf  (default): " in out
    assert "  kestrel  (default): " in out
    assert max(len(line) for line in out.splitlines() if line.startswith("      ")) <= 100


@pytest.mark.parametrize("name,kind", [("kalman", "trackers"), ("dcf", "single"),
                                       ("kestrel", "models"), ("haar", "faces"),
                                       ("texture", "liveness")])
def test_one_name_is_searched_everywhere_and_shows_parameter_docs(name, kind, capsys):
    assert main(["methods", name]) == 0
    out = capsys.readouterr().out
    family = FAMILIES[kind]
    lines = out.splitlines()
    assert lines[0] == f"{family.title}  (--kind {kind}; used by {family.options})"
    entries = [line for line in lines if line.startswith("  ") and not line.startswith("   ")]
    entries = [line for line in entries if line.split(":")[0].strip() != "default auto"]
    assert len(entries) == 1 and entries[0].startswith(f"  {name}")
    documented = [p for p in family.registry.describe(name) if p.doc]
    assert documented, name
    first_words = " ".join(documented[0].doc.split()[:3])
    assert first_words in " ".join(out.split())
    (record,) = _json(capsys, name)
    assert record["kind"] == kind and record["name"] == name


def test_kalman_documents_the_multi_tracker_parameters(capsys):
    params = {p.name for p in TRACKERS.describe("kalman")}
    assert {"max_misses", "min_hits"} <= params
    (record,) = _json(capsys, "kalman")
    assert {p["name"] for p in record["parameters"]} == params
    assert record["default"] is True


def test_unknown_name_is_one_line_listing_where_to_look(capsys):
    assert main(["methods", "kalmn"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert captured.out == "" and len(err) == 1
    for family in FAMILIES.values():
        assert family.singular in err[0]
    assert "did you mean kalman" in err[0] and "`livetrack methods`" in err[0]


def test_a_name_of_another_kind_says_which(capsys):
    assert main(["methods", "kestrel", "--kind", "single"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "no single-object tracker" in err[0] and "--kind models" in err[0]


def test_bad_kind_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["methods", "--kind", "nope"])
    assert exc.value.code == 2 and "invalid choice" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="choose one of: models, trackers"):
        method_records(kind="nope")


def test_format_wraps_parameters_at_item_boundaries():
    record = {"kind": "trackers", "name": "x", "summary": "s", "default": False,
              "parameters": [{"name": f"p{i}", "default": (0.5, 0.25), "type": "", "doc": ""}
                             for i in range(20)]}
    lines = format_records([record]).splitlines()
    params = [line.strip() for line in lines[2:]]
    assert all(len(line) <= 100 for line in lines)
    assert " ".join(params).count("(0.5, 0.25)") == 20  # no tuple split across lines
