"""Property-based fuzzing of every reader of user input (Hypothesis).

Arbitrary bytes, text and structured-ish values fed to the MOTChallenge readers, the OTB and
VOT ground-truth readers, the CDnet reader (temporalROI.txt and small ground-truth masks),
the deployment-file loader (and the analytics it builds), the colour-rule file, the liveness
model manifest and the parameter path (``parse_params`` -> ``split_params`` -> the blob stage,
a background model and a tracker, applied to two small frames) must end in a
:class:`~livetrack.errors.LivetrackError` or a valid result, never in another exception or a
numpy warning.  Runs are derandomised (the same examples every time) and small.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from livetrack.config import example_config_path, load_config, parse_config
from livetrack.errors import LivetrackError

pytestmark = pytest.mark.filterwarnings("error")  # an overflow warning is a failure too


def fuzz(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _ends_well(fn, *args, **kwargs) -> Any:
    """``fn(...)``, or None when it raised a LivetrackError (anything else propagates)."""
    try:
        return fn(*args, **kwargs)
    except LivetrackError as exc:
        assert str(exc) and "\n" not in str(exc), repr(exc)
        return None


# --------------------------------------------------------------------------- text strategies

WILD = st.one_of(
    st.integers(-(10**12), 10**12).map(str),
    st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr),
    st.sampled_from(["1e39", "-1e39", "1e308", "4e9", "2147483648", "2147483647", "1000000",
                     "1e-300", "nan", "inf", "-inf", "-0", "1_000", "0x1F", "", " ", "abc",
                     "\u0661", "1e-320", "9" * 40]),
)
PLAIN = st.one_of(st.integers(-1, 30).map(str), st.floats(0, 40).map(lambda v: f"{v:.2f}"))


def field(plain: st.SearchStrategy[str] = PLAIN) -> st.SearchStrategy[str]:
    """Mostly plausible (so that whole rows reach the later checks), one time in four wild."""
    return st.one_of(plain, plain, plain, WILD)


NUMBER = field()
SEPARATOR = st.sampled_from([",", " ", "\t", ", ", ";"])
ENDING = st.sampled_from(["\n", "\r\n", "\r"])


def rows_text(min_fields: int = 0, max_fields: int = 11, max_rows: int = 6):
    line = st.tuples(st.lists(NUMBER, min_size=min_fields, max_size=max_fields), SEPARATOR).map(
        lambda t: t[1].join(t[0]))
    return st.tuples(st.lists(line, max_size=max_rows), ENDING).map(lambda t: t[1].join(t[0]))


#: a MOTChallenge row: frame, id, x, y, w, h, score and up to three more columns
MOT_ROW = st.tuples(st.lists(st.one_of(field(st.integers(1, 5).map(str))), min_size=1,
                             max_size=1),
                    st.lists(field(st.integers(-1, 5).map(str)), min_size=1, max_size=1),
                    st.lists(field(), min_size=5, max_size=8), SEPARATOR).map(
    lambda t: t[3].join([*t[0], *t[1], *t[2]]))
MOT_TEXT = st.tuples(st.lists(MOT_ROW, max_size=5), ENDING).map(lambda t: t[1].join(t[0]))
#: an OTB / VOT row: 4 or 8 numbers
SOT_TEXT = st.tuples(st.lists(st.tuples(st.sampled_from([4, 8]), SEPARATOR).flatmap(
    lambda n: st.lists(field(), min_size=n[0], max_size=n[0]).map(n[1].join)), max_size=5),
    ENDING).map(lambda t: t[1].join(t[0]))
CONTENT = st.one_of(rows_text().map(str.encode), st.binary(max_size=120),
                    st.text(max_size=80).map(lambda s: s.encode("utf-8", "surrogatepass")))


def _write(path: Path, data: bytes | str) -> Path:
    path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))
    return path


# --------------------------------------------------------------------------- MOTChallenge


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@fuzz(200)
@given(data=st.one_of(MOT_TEXT.map(str.encode), MOT_TEXT.map(str.encode), CONTENT))
def test_mot_readers_end_in_an_error_or_valid_rows(scratch, data):
    from livetrack.io.mot import (
        read_mot_detections,
        read_mot_ground_truth,
        read_mot_rows,
        read_mot_tracks,
    )

    path = _write(scratch / "det.txt", data)
    for kind in ("detections", "ground truth", "tracks"):
        rows = _ends_well(read_mot_rows, path, kind=kind)
        if rows is not None:
            assert rows.shape[1:] == (7,) and np.isfinite(rows).all()
    dets = _ends_well(read_mot_detections, path, min_score=0.5)
    for frame, d in (dets or {}).items():
        assert frame >= 1 and np.isfinite(d.xyxy).all() and np.isfinite(d.score).all()
    for reader in (read_mot_ground_truth, read_mot_tracks):
        for frame, boxes in (_ends_well(reader, path) or {}).items():
            assert frame >= 1 and np.isfinite(boxes.xyxy).all() and (boxes.ids >= 0).all()


# --------------------------------------------------------------------------- OTB / VOT


@pytest.fixture(scope="module")
def sot_dirs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("sot")
    out = {}
    for layout, folder, digits in (("otb", "img", 4), ("vot", "color", 8)):
        seq = root / layout
        (seq / folder).mkdir(parents=True)
        for i in range(1, 5):
            cv2.imwrite(str(seq / folder / f"{i:0{digits}d}.png"), np.full((12, 16, 3), 9 * i,
                                                                           np.uint8))
        out[layout] = seq
    return out


JSON_SCALAR = st.one_of(st.none(), st.booleans(), st.integers(-(10**20), 10**20),
                        st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=6))
JSON = st.recursive(JSON_SCALAR, lambda children: st.one_of(
    st.lists(children, max_size=3),
    st.dictionaries(st.sampled_from(["startFrame", "endFrame", "kind", "x"]), children,
                    max_size=3)), max_leaves=8)


@fuzz(120)
@given(gt=st.one_of(SOT_TEXT.map(str.encode), SOT_TEXT.map(str.encode), CONTENT),
       cfg=st.one_of(st.none(), JSON.map(json.dumps),
                     st.fixed_dictionaries({"startFrame": st.integers(-3, 6),
                                            "endFrame": st.integers(-3, 6)}).map(json.dumps),
                     st.binary(max_size=20)))
def test_sot_readers_end_in_an_error_or_a_valid_sequence(sot_dirs, gt, cfg):
    from livetrack.io.sot import read_sot_sequence

    otb, vot = sot_dirs["otb"], sot_dirs["vot"]
    _write(otb / "groundtruth_rect.txt", gt)
    _write(vot / "groundtruth.txt", gt)
    (otb / "cfg.json").unlink(missing_ok=True)
    if cfg is not None:
        _write(otb / "cfg.json", cfg)
    for root in (otb, vot):
        seq = _ends_well(read_sot_sequence, root)
        if seq is None:
            continue
        assert seq.boxes.shape == (4, 4) and seq.has_groundtruth.any()
        ok = seq.boxes[seq.has_groundtruth]
        assert (ok[:, 2] > ok[:, 0]).all() and (ok[:, 3] > ok[:, 1]).all()
        _ends_well(seq.check_inside, 16, 12)


# --------------------------------------------------------------------------- CDnet


@pytest.fixture(scope="module")
def cdnet_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cdnet") / "seq"
    (root / "input").mkdir(parents=True)
    (root / "groundtruth").mkdir()
    for k in range(1, 5):
        cv2.imwrite(str(root / "input" / f"in{k:06d}.jpg"), np.zeros((12, 16, 3), np.uint8))
    return root


@fuzz(100)
@given(roi=st.one_of(rows_text(0, 3, 2).map(str.encode), CONTENT),
       masks=st.lists(st.one_of(st.none(), st.just(b"not a png"),
                                st.tuples(st.integers(1, 20), st.integers(1, 20))),
                      min_size=4, max_size=4))
def test_cdnet_reader_ends_in_an_error_or_valid_masks(cdnet_dir, roi, masks):
    from livetrack.io.cdnet import read_cdnet_sequence

    _write(cdnet_dir / "temporalROI.txt", roi)
    for k, mask in enumerate(masks, 1):
        path = cdnet_dir / "groundtruth" / f"gt{k:06d}.png"
        path.unlink(missing_ok=True)
        if isinstance(mask, bytes):
            path.write_bytes(mask)
        elif mask is not None:
            cv2.imwrite(str(path), np.full(mask, 255, np.uint8))
    seq = _ends_well(read_cdnet_sequence, cdnet_dir)
    if seq is None:
        return
    assert 1 <= seq.roi_first <= seq.roi_last <= 4
    for k in range(seq.roi_first, seq.roi_last + 1):
        gt = _ends_well(seq.read_groundtruth, k, (12, 16))
        assert gt is None or gt.shape == (12, 16)


# --------------------------------------------------------------------------- deployment files

KEYS = ["output", "folder", "db", "camera", "id", "source", "detect_size", "fps", "detector",
        "method", "params", "shadows", "blobs", "tracker", "name", "zone", "line", "polygon",
        "a", "b", "calibration", "stationary", "heatmap", "snapshots", "min_area", "grid"]
TOML_SCALAR = st.one_of(
    st.booleans(), st.integers(-(2**63), 2**63 - 1), st.floats(width=64), st.text(max_size=8),
    st.sampled_from(["synth:n_frames=3", "kestrel", "framediff", "kalman", "320x240", "0", "",
                     "../x", "zone"]))
TOML = st.recursive(TOML_SCALAR, lambda children: st.one_of(
    st.lists(children, max_size=4), st.dictionaries(st.sampled_from(KEYS), children, max_size=4)),
    max_leaves=14)


def _leaves(value: Any, path: tuple = ()) -> list[tuple]:
    if isinstance(value, dict):
        return [leaf for k, v in value.items() for leaf in _leaves(v, (*path, k))] or [path]
    if isinstance(value, list):
        return [leaf for i, v in enumerate(value) for leaf in _leaves(v, (*path, i))] or [path]
    return [path]


def _replace(doc: Any, path: tuple, new: Any) -> Any:
    if not path:
        return new
    head, *rest = path
    copy = list(doc) if isinstance(doc, list) else dict(doc)
    copy[head] = _replace(doc[head], tuple(rest), new)
    return copy


EXAMPLE = tomllib.loads(example_config_path().read_text())
EXAMPLE_LEAVES = _leaves(EXAMPLE)


def _check_deployment(deployment: Any) -> None:
    """Build what a job builds from a valid deployment: analytics and stage parameters."""
    from livetrack.apps.run import split_params
    from livetrack.apps.site import build_stages
    from livetrack.motion.blobs import BlobConfig
    from livetrack.motion.registry import MODELS
    from livetrack.track.registry import TRACKERS

    for cam in deployment.cameras:
        _ends_well(build_stages, cam, None)
        if cam.detector.method in MODELS and cam.tracker.name in TRACKERS:
            merged = {f"detector.{k}": v for k, v in cam.detector.params.items()}
            merged.update({f"blobs.{k}": v for k, v in cam.detector.blobs.items()})
            merged.update({f"tracker.{k}": v for k, v in cam.tracker.params.items()})
            split = _ends_well(split_params, merged, cam.detector.method, cam.tracker.name)
            if split is not None:
                _ends_well(MODELS.check, cam.detector.method, split[0])
                _ends_well(TRACKERS.check, cam.tracker.name, split[1])
                _ends_well(BlobConfig, **split[2])


@fuzz(150)
@given(doc=st.one_of(
    st.dictionaries(st.sampled_from(KEYS), TOML, max_size=4),
    st.tuples(st.sampled_from(range(len(EXAMPLE_LEAVES))), TOML).map(
        lambda t: _replace(EXAMPLE, EXAMPLE_LEAVES[t[0]], t[1]))))
def test_deployment_loader_ends_in_an_error_or_a_valid_deployment(scratch, doc):
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):  # not every value tree is a TOML document
        assume(False)
    deployment = _ends_well(load_config, _write(scratch / "site.toml", text))
    if deployment is not None:
        assert deployment.cameras and all(isinstance(c.id, str) and c.id for c in deployment.cameras)
        _check_deployment(deployment)
    _ends_well(parse_config, doc)


@fuzz(60)
@given(data=CONTENT)
def test_deployment_and_colour_files_of_any_bytes_are_one_line_errors(scratch, data):
    from livetrack.detect.color import ColorRuleDetector

    path = _write(scratch / "any.toml", data)
    _ends_well(load_config, path)
    _ends_well(ColorRuleDetector.from_toml, path)


COLOUR_KEYS = ["class", "detector", "name", "hsv_min", "hsv_max", "ranges", "min_area",
               "min_width", "min_height", "suppress_within", "blur", "open_size", "merge_gap"]
COLOUR = st.recursive(TOML_SCALAR, lambda children: st.one_of(
    st.lists(children, max_size=3),
    st.dictionaries(st.sampled_from(COLOUR_KEYS), children, max_size=4)), max_leaves=12)


@fuzz(100)
@given(doc=st.dictionaries(st.sampled_from(["class", "detector"]), COLOUR, max_size=2))
def test_colour_rules_end_in_an_error_or_a_detector(doc):
    from livetrack.detect.color import ColorRuleDetector

    detector = _ends_well(ColorRuleDetector.from_dict, doc)
    if detector is not None:
        detector.detect(np.full((16, 16, 3), 128, np.uint8))


# --------------------------------------------------------------------------- liveness manifest


@fuzz(80)
@given(manifest=st.one_of(JSON, st.fixed_dictionaries(
    {"kind": st.one_of(st.sampled_from(["texture", "cnn"]), JSON),
     "labels": st.one_of(st.just(["fake", "real"]), JSON),
     "preprocessing": st.one_of(JSON, st.dictionaries(
         st.sampled_from(["feature", "size", "color_spaces", "radii", "points", "grid", "mean",
                          "std"]), JSON, max_size=8)),
     "meta": JSON})))
def test_liveness_manifest_ends_in_a_model_error(scratch, manifest):
    from livetrack.liveness.model import load_model

    folder = scratch / "model"
    folder.mkdir(exist_ok=True)
    _write(folder / "model.json", json.dumps(manifest))
    _write(folder / "svm.joblib", b"")
    _write(folder / "net.onnx", b"")
    assert _ends_well(load_model, folder) is None  # no payload is a model


# --------------------------------------------------------------------------- parameters

#: cheap background models whose every parameter the fuzzer may set
MODELS_FUZZED = ("framediff", "median", "gaussian", "mog2")
#: values that broke a parameter once (a kernel of 2**31, a sigma of 1e-300, a string)
EXTREME = st.sampled_from(["2147483647", "1000000", "1e-300", "1e39", "nan", "-1", "0", "abc",
                           "0.5", "true"])


def _param_names(model: str) -> list[str]:
    from dataclasses import fields

    from livetrack.apps.run import tracker_parameter_names
    from livetrack.motion.blobs import BlobConfig
    from livetrack.motion.registry import MODELS

    names = {p.name for p in MODELS.describe(model)}
    names |= {f"blobs.{f.name}" for f in fields(BlobConfig)} | tracker_parameter_names("kalman")
    return sorted(names) + ["shadows", "scene_cut", "tracker.min_hits", "detector.threshold",
                            "nope", "x.y", "", " "]


PARAM_VALUES = st.one_of(NUMBER, EXTREME, EXTREME, st.sampled_from(
    ["true", "no", "none", "'4'", "fill", "mean", "giou", "(1, 2)", "[1, 2]", "= 3"]))


def _items(model: str) -> st.SearchStrategy[list[str]]:
    from livetrack.motion.registry import MODELS

    own = st.dictionaries(st.sampled_from(sorted(p.name for p in MODELS.describe(model))),
                          PARAM_VALUES, min_size=1, max_size=3)
    other = st.dictionaries(st.sampled_from(_param_names(model)), PARAM_VALUES, max_size=2)
    junk = st.lists(st.text(max_size=12), max_size=1)
    return st.tuples(own, other, junk).map(
        lambda t: [f"{k}={v}" for k, v in (*t[0].items(), *t[1].items())] + t[2])


@fuzz(250)
@given(case=st.sampled_from(MODELS_FUZZED).flatmap(lambda m: st.tuples(st.just(m), _items(m))))
def test_params_end_in_a_config_error_or_a_working_pipeline(case):
    from livetrack.apps.run import build_detector, build_tracker, split_params
    from livetrack.textvalues import parse_params

    model, items = case
    params = _ends_well(parse_params, items)
    if params is None:
        return
    split = _ends_well(split_params, params, model, "kalman")
    if split is None:
        return
    det_params, trk_params, blob_params = split
    detector = _ends_well(build_detector, model, blob_params, **det_params)
    tracker = _ends_well(build_tracker, "kalman", motion=True, **trk_params)
    if detector is None or tracker is None:
        return
    rng = np.random.default_rng(0)
    for _ in range(3):
        frame = rng.integers(0, 255, (24, 32, 3), dtype=np.uint8)
        frame[4:14, 6:18] = 255
        detections = detector.detect(frame)
        assert np.isfinite(detections.xyxy).all()
        tracks = tracker.update(detections, frame)
        assert all(math.isfinite(float(v)) for t in tracks for v in np.ravel(t.xyxy))
