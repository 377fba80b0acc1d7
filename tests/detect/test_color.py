"""Tests of livetrack.detect.color on scenes drawn with cv2 (boxes known exactly)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from livetrack.detect.color import EXAMPLE_CLASS_FILE, ColorClass, ColorRuleDetector
from livetrack.errors import ConfigError

H, W = 240, 320
RED = (0, 0, 200)  # BGR, hue ~0
DEEP_RED = (50, 0, 210)  # hue ~173: red on the other side of the hue wrap
BLUE = (200, 60, 30)  # hue ~114
YELLOW = (0, 220, 230)  # hue ~28

RED_PLAYER = (40, 60, 80, 180)  # xyxy, exclusive x2 / y2
DEEP_RED_FLAG = (100, 10, 130, 50)
BLUE_PLAYER = (200, 50, 240, 170)
BALL_BESIDE = (132, 112, 149, 129)  # circle (140, 120) r 8: within both players' vertical bounds
BALL_FREE = (142, 207, 159, 224)  # circle (150, 215) r 8: below both players
RED_LINE = (250, 220, 300, 225)  # 50 x 5: big enough in area, too flat for min_height


def _scene(seed: int = 0) -> np.ndarray:
    """Low-saturation textured field with coloured, noisy shapes on it."""
    rng = np.random.default_rng(seed)
    texture = cv2.GaussianBlur(rng.normal(0, 1, (H, W)).astype(np.float32), (0, 0), 3)
    texture *= 30 / texture.std()
    img = np.empty((H, W, 3), np.float32)
    img[:] = (90, 120, 95)  # greyish green
    img += texture[:, :, None]
    shapes = np.zeros((H, W, 3), np.uint8)
    paint = np.zeros((H, W), np.uint8)

    def rect(box, color):
        cv2.rectangle(shapes, box[:2], (box[2] - 1, box[3] - 1), color, -1)
        cv2.rectangle(paint, box[:2], (box[2] - 1, box[3] - 1), 255, -1)

    def disc(centre, r, color):
        cv2.circle(shapes, centre, r, color, -1)
        cv2.circle(paint, centre, r, 255, -1)

    rect(RED_PLAYER, RED)
    rect(DEEP_RED_FLAG, DEEP_RED)
    rect(BLUE_PLAYER, BLUE)
    rect(RED_LINE, RED)
    disc((140, 120), 8, YELLOW)
    disc((150, 215), 8, YELLOW)
    disc((290, 20), 2, YELLOW)  # 13 px speck: below the ball's min_area
    on = paint > 0
    img[on] = shapes[on]
    img += rng.normal(0, 6, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def _classes(ball_suppress=("red", "blue"), red_ranges=None) -> list[ColorClass]:
    red = red_ranges or (((170, 120, 70), (10, 255, 255)),)  # wrapped hue range
    return [
        ColorClass("red", red, min_area=150, min_height=15),
        ColorClass("blue", (((100, 120, 60), (125, 255, 255)),), min_area=150, min_height=15),
        ColorClass(
            "ball", (((20, 120, 120), (34, 255, 255)),), min_area=20, suppress_within=ball_suppress
        ),
    ]


def _by_class(det, names):
    out: dict[str, list[list[float]]] = {n: [] for n in names}
    for box, k in zip(det.xyxy.tolist(), det.class_id.tolist(), strict=True):
        out[names[k]].append(box)
    return out


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    return _scene()


def test_each_class_found_with_exact_box_and_rules_applied(scene):
    det = ColorRuleDetector(_classes())
    assert det.class_names == ["red", "blue", "ball"]
    found = _by_class(det.detect(scene), det.class_names)
    # red: both sides of the hue wrap; the flat line is dropped by min_height
    assert sorted(found["red"]) == sorted([list(RED_PLAYER), list(DEEP_RED_FLAG)])
    assert found["blue"] == [list(BLUE_PLAYER)]
    # ball: the speck is dropped by min_area, the ball beside the players by suppress_within
    assert found["ball"] == [list(BALL_FREE)]


def test_vertical_bounds_rule_can_be_disabled(scene):
    det = ColorRuleDetector(_classes(ball_suppress=()))
    found = _by_class(det.detect(scene), det.class_names)
    assert sorted(found["ball"]) == sorted([list(BALL_BESIDE), list(BALL_FREE)])
    # suppressing only within "blue" still drops it (its extent is within the blue player's too)
    det = ColorRuleDetector(_classes(ball_suppress=("blue",)))
    assert _by_class(det.detect(scene), det.class_names)["ball"] == [list(BALL_FREE)]


def test_vertical_bounds_rule_is_containment_not_overlap():
    img = np.full((100, 200, 3), 128, np.uint8)
    cv2.rectangle(img, (10, 20), (29, 79), RED, -1)  # red y 20..80
    cv2.rectangle(img, (100, 30), (114, 44), YELLOW, -1)  # y 30..45: inside
    cv2.rectangle(img, (150, 70), (164, 89), YELLOW, -1)  # y 70..90: overlaps, sticks out
    det = ColorRuleDetector(_classes(ball_suppress=("red",)))
    found = _by_class(det.detect(img), det.class_names)
    assert found["ball"] == [[150, 70, 165, 90]]


def test_hue_wrap_needed_for_red(scene):
    # a plain 0..10 range misses the red on the far side of the wrap
    det = ColorRuleDetector(_classes(red_ranges=(((0, 120, 70), (10, 255, 255)),)))
    found = _by_class(det.detect(scene), det.class_names)
    assert list(DEEP_RED_FLAG) not in found["red"]
    assert list(RED_PLAYER) in found["red"]
    # two explicit ranges give the same result as one wrapped range
    two = (((0, 120, 70), (10, 255, 255)), ((170, 120, 70), (179, 255, 255)))
    a = ColorRuleDetector(_classes(red_ranges=two)).detect(scene)
    b = ColorRuleDetector(_classes()).detect(scene)
    np.testing.assert_array_equal(a.xyxy, b.xyxy)
    np.testing.assert_array_equal(a.class_id, b.class_id)


def test_min_width_rule():
    img = np.full((100, 200, 3), 128, np.uint8)
    cv2.rectangle(img, (10, 10), (17, 89), BLUE, -1)  # 8 wide, 80 tall
    cv2.rectangle(img, (50, 10), (89, 89), BLUE, -1)
    classes = [ColorClass("blue", (((100, 120, 60), (125, 255, 255)),), min_width=10)]
    det = ColorRuleDetector(classes).detect(img)
    assert det.xyxy.tolist() == [[50, 10, 90, 90]]
    assert det.class_id.tolist() == [0]
    assert 0.95 < det.score[0] <= 1.0


def test_from_toml_and_packaged_example(tmp_path: Path, scene):
    text = """
[detector]
open_size = 3
merge_gap = 4

[[class]]
name = "red"
hsv_min = [170, 120, 70]
hsv_max = [10, 255, 255]
min_area = 150
min_height = 15

[[class]]
name = "blue"
ranges = [{ hsv_min = [100, 120, 60], hsv_max = [125, 255, 255] }]
min_area = 150
min_height = 15

[[class]]
name = "ball"
hsv_min = [20, 120, 120]
hsv_max = [34, 255, 255]
min_area = 20
suppress_within = ["red", "blue"]
"""
    path = tmp_path / "classes.toml"
    path.write_text(text)
    det = ColorRuleDetector.from_toml(path)
    ref = ColorRuleDetector(_classes()).detect(scene)
    got = det.detect(scene)
    np.testing.assert_array_equal(got.xyxy, ref.xyxy)
    np.testing.assert_array_equal(got.class_id, ref.class_id)

    example = ColorRuleDetector.from_toml(EXAMPLE_CLASS_FILE)
    assert example.class_names == ["red_team", "blue_team", "ball"]
    assert example.blur == 3
    found = _by_class(example.detect(scene), example.class_names)
    assert len(found["red_team"]) == 2 and len(found["blue_team"]) == 1
    assert len(found["ball"]) == 1


GOOD_CLASS = 'name = "ball"\nhsv_min = [20, 120, 120]\nhsv_max = [34, 255, 255]\n'


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ('[[class]]\nname = "ball"\nhsv_min = [20, 120, 120]\n', "hsv_max"),
        ('[[class]]\nhsv_min = [20, 120, 120]\nhsv_max = [34, 255, 255]\n', "name"),
        ('[[class]]\nname = "ball"\nhsv_min = [20, 120, 120]\nhsv_max = [200, 255, 255]\n', "hsv_max"),
        ('[[class]]\nname = "ball"\nhsv_min = [20, -1, 120]\nhsv_max = [30, 255, 255]\n', "hsv_min"),
        ('[[class]]\nname = "ball"\nhsv_min = [20, 120]\nhsv_max = [30, 255, 255]\n', "hsv_min"),
        ("[[class]]\n" + GOOD_CLASS + "colour = 3\n", "colour"),
        ("[[class]]\n" + GOOD_CLASS + "min_area = -5\n", "min_area"),
        ("[[class]]\n" + GOOD_CLASS + 'suppress_within = ["net"]\n', "net"),
        ("[[class]]\n" + GOOD_CLASS + 'suppress_within = ["ball"]\n', "suppress_within"),
        ("[[class]]\n" + GOOD_CLASS + "[[class]]\n" + GOOD_CLASS, "duplicate"),
        ("[detector]\nblur = 4\n[[class]]\n" + GOOD_CLASS, "blur"),
        ("[detector]\nopen_size = '3'\n[[class]]\n" + GOOD_CLASS, "open_size"),
        ("[detector]\nsmooth = 1\n[[class]]\n" + GOOD_CLASS, "smooth"),
        ("title = 'x'\n", "title"),
        ("[detector]\nblur = 3\n", "class"),
        ("[[class]]\nname = 'ball'\nhsv_min = [20, 120, 120\n", "TOML"),
    ],
)
def test_bad_toml_raises_config_error_naming_file_and_key(tmp_path: Path, body: str, key: str):
    path = tmp_path / "bad_classes.toml"
    path.write_text(body)
    with pytest.raises(ConfigError) as info:
        ColorRuleDetector.from_toml(path)
    msg = str(info.value)
    assert "bad_classes.toml" in msg
    assert key in msg
    assert "\n" not in msg


def test_missing_file_and_bad_image(tmp_path: Path):
    with pytest.raises(ConfigError, match="nope.toml"):
        ColorRuleDetector.from_toml(tmp_path / "nope.toml")
    det = ColorRuleDetector(_classes())
    with pytest.raises(ConfigError, match="colour"):
        det.detect(np.zeros((20, 20), np.uint8))
