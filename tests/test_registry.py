from dataclasses import dataclass

import pytest

from livetrack.errors import ConfigError
from livetrack.registry import Registry, configured_by


def factory(threshold: int = 30, alpha: float = 0.5):
    """Make a thing.

    Parameters
    ----------
    threshold : int
        Grey-level threshold,
        continued on a second line.
    alpha : float
        Learning rate.

    Returns
    -------
    dict
    """
    return {"threshold": threshold, "alpha": alpha}


@pytest.fixture
def reg():
    r = Registry("widget")
    r.add("f", f"{__name__}:factory")
    return r


def test_build_and_describe(reg):
    assert reg.build("f", threshold=3) == {"threshold": 3, "alpha": 0.5}
    params = {p.name: p for p in reg.describe("f")}
    assert params["threshold"].default == 30
    assert params["threshold"].doc == "Grey-level threshold, continued on a second line."
    assert params["alpha"].doc == "Learning rate."
    assert reg.summary("f") == "Make a thing."


def test_unknown_name_lists_choices(reg):
    with pytest.raises(ConfigError, match="unknown widget 'g'; choose one of: f"):
        reg.build("g")


def test_unknown_parameter(reg):
    with pytest.raises(ConfigError, match="has no parameter beta; valid: threshold, alpha"):
        reg.build("f", beta=1)


def test_duplicate_name(reg):
    with pytest.raises(ValueError):
        reg.add("f", "x:y")


def test_every_motion_model_is_documented():
    from livetrack.motion.registry import DEFAULT_MODEL, MODELS

    assert DEFAULT_MODEL in MODELS
    for name in MODELS.names():
        assert MODELS.summary(name)
        for p in MODELS.describe(name):
            assert p.doc, f"{name}.{p.name} has no docstring entry"


# ----------------------------------------------------------------- build: what it checks
def buggy_division(threshold: int = 30):
    """A factory with a bug in its body."""
    return threshold / 0


def buggy_type(threshold: int = 30):
    """A factory whose body raises TypeError (a bug, not a bad parameter)."""
    return len(threshold)


def buggy_value(threshold: int = 30):
    """A factory whose body raises ValueError (a bug, not a bad parameter)."""
    return int("not a number")


def required(size: int, alpha: float | None = None):
    """A factory with a required parameter."""
    return size, alpha


def delegating(**params):
    """A factory that takes anything and checks it itself."""
    return params


@pytest.fixture
def bugs():
    r = Registry("widget")
    for name in ("buggy_division", "buggy_type", "buggy_value", "required", "delegating"):
        r.add(name, f"{__name__}:{name}")
    return r


@pytest.mark.parametrize(
    "name, error", [("buggy_division", ZeroDivisionError), ("buggy_type", TypeError),
                    ("buggy_value", ValueError)]
)
def test_errors_raised_inside_a_factory_propagate_unchanged(bugs, name, error):
    with pytest.raises(error) as info:
        bugs.build(name, threshold=3)
    assert not isinstance(info.value, ConfigError)


def test_unknown_parameter_names_it_and_the_valid_ones(bugs):
    with pytest.raises(ConfigError) as info:
        bugs.build("required", size=1, colour=2, beta=3)
    assert str(info.value) == "widget 'required' has no parameter beta, colour; valid: size, alpha"


def test_missing_required_parameter_is_a_config_error(bugs):
    with pytest.raises(ConfigError, match="widget 'required'.*size"):
        bugs.build("required")
    assert bugs.build("required", size=2) == (2, None)


@pytest.mark.parametrize(
    "params, ok",
    [
        (dict(size="4"), False),  # a string for an int
        (dict(size=None), False),  # None for a required int
        (dict(size=[4]), False),
        (dict(size=4.0), True),  # numbers are left to the factory's range checks
        (dict(size=4, alpha=None), True),  # None where the annotation allows it
        (dict(size=4, alpha="fast"), False),
    ],
)
def test_value_kinds_are_checked_against_the_annotations(bugs, params, ok):
    if ok:
        bugs.build("required", **params)
    else:
        with pytest.raises(ConfigError, match="widget 'required': .* is a .*; pass "):
            bugs.build("required", **params)


def test_kwargs_factory_without_config_class_checks_its_own_names(bugs):
    assert bugs.build("delegating", anything=1) == {"anything": 1}
    assert bugs.describe("delegating") == []


# ----------------------------------------------------------------- config dataclasses
@dataclass(frozen=True)
class WidgetConfig:
    """Parameters of a widget.

    Parameters
    ----------
    size : int
        Side in pixels.
    mode : str
        ``"fast"`` or ``"slow"``.
    rate : float or None
        Learning rate (None: automatic).
    """

    size: int = 8
    mode: str = "fast"
    rate: float | None = None

    def __post_init__(self) -> None:
        if self.size < 1:
            raise ConfigError(f"WidgetConfig size={self.size} must be >= 1")


class Widget:
    """A widget built from a WidgetConfig."""

    config_class = WidgetConfig

    def __init__(self, config: WidgetConfig | None = None, **params) -> None:
        self.config = WidgetConfig(**params) if config is None else config


@configured_by(WidgetConfig, fixed=("mode",))
def slow_widget(size: int = 32, **params) -> Widget:
    """The slow preset.

    Parameters
    ----------
    size : int
        Larger than the default.
    **params
        Any other widget parameter.
    """
    return Widget(size=size, mode="slow", **params)


@pytest.fixture
def widgets():
    r = Registry("widget")
    r.add("widget", f"{__name__}:Widget")
    r.add("slow", f"{__name__}:slow_widget")
    return r


def test_describe_lists_the_config_fields(widgets):
    params = widgets.describe("widget")
    assert [(p.name, p.default, p.annotation) for p in params] == [
        ("size", 8, "int"), ("mode", "fast", "str"), ("rate", None, "float | None")
    ]
    assert params[2].doc == "Learning rate (None: automatic)."


def test_describe_a_preset_lists_its_own_parameters_then_the_other_fields(widgets):
    params = widgets.describe("slow")
    assert [(p.name, p.default) for p in params] == [("size", 32), ("rate", None)]  # mode fixed
    assert params[0].doc == "Larger than the default."
    assert params[1].doc == "Learning rate (None: automatic)."
    assert slow_widget.config_class is WidgetConfig and slow_widget.fixed_fields == ("mode",)


def test_build_checks_config_field_names_and_kinds(widgets):
    assert widgets.build("widget", size=3, rate=0.5).config == WidgetConfig(size=3, rate=0.5)
    assert widgets.build("slow", rate=0.1).config == WidgetConfig(size=32, mode="slow", rate=0.1)
    with pytest.raises(ConfigError, match="no parameter colour; valid: config, size, mode, rate"):
        widgets.build("widget", colour=1)
    with pytest.raises(ConfigError, match="no parameter mode; valid: size, rate"):
        widgets.build("slow", mode="fast")  # fixed by the preset
    with pytest.raises(ConfigError, match="rate='x' is a str; pass float | None"):
        widgets.build("slow", rate="x")
    with pytest.raises(ConfigError, match="size=0 must be >= 1"):  # the dataclass's own check
        widgets.build("widget", size=0)


def test_configured_by_needs_a_dataclass_and_its_fields():
    with pytest.raises(TypeError):
        configured_by(dict)
    with pytest.raises(TypeError, match="colour"):
        configured_by(WidgetConfig, fixed=("colour",))


# ----------------------------------------------------------------- the real registries
def _registries():
    from livetrack.detect.faces import FACE_DETECTORS
    from livetrack.motion.registry import MODELS
    from livetrack.track.registry import TRACKERS
    from livetrack.track.single.registry import SINGLE_TRACKERS

    return {"MODELS": MODELS, "TRACKERS": TRACKERS, "SINGLE_TRACKERS": SINGLE_TRACKERS,
            "FACE_DETECTORS": FACE_DETECTORS}


@pytest.mark.parametrize(
    "registry, name, params, match",
    [
        ("MODELS", "kde", dict(n_samples=-1), "n_samples"),
        ("MODELS", "framediff", dict(threshold="high"), "threshold='high' is a str"),
        ("MODELS", "kestrel", dict(seed=-1), "seed"),
        ("MODELS", "gaussian", dict(warmup=-1), "warmup"),
        ("MODELS", "gsoc", dict(n_samples=1), "n_samples"),
        ("MODELS", "gsoc", dict(blinking_supression_decay=-1.0), "blinking_supression_decay"),
        ("TRACKERS", "kalman", dict(max_misses=-1), "max_misses"),
        ("TRACKERS", "kalman", dict(min_hits=None), "min_hits=None is a NoneType"),
        ("TRACKERS", "sort", dict(max_misses=-1), "max_misses"),
        ("TRACKERS", "kalman_ca", dict(motion_model="cv"), "no parameter motion_model"),
        ("TRACKERS", "kalman_rw", dict(process_noise=-1.0), "process_noise"),
        ("SINGLE_TRACKERS", "particle", dict(n_particles=-1), "n_particles"),
        ("SINGLE_TRACKERS", "ncc", dict(scales=-1), "scales=-1 is a int"),
        ("SINGLE_TRACKERS", "dcf", dict(padding=-1.0), "padding"),
        ("SINGLE_TRACKERS", "kalman_dcf", dict(max_coast=-1), "max_coast"),
        ("SINGLE_TRACKERS", "kalman_dcf", dict(tracker_params=3), "tracker_params=3"),
        ("SINGLE_TRACKERS", "kalman_dcf", dict(tracker_params={"bogus": 1}), "no parameter bogus"),
        ("FACE_DETECTORS", "yunet", dict(confidence=1.5), "confidence=1.5"),
        ("FACE_DETECTORS", "yunet", dict(top_k=-1), "top_k=-1"),
        ("FACE_DETECTORS", "haar", dict(min_neighbors=-1), "min_neighbors=-1"),
        ("FACE_DETECTORS", "haar", dict(scale_factor=0.5), "scale_factor=0.5"),
    ],
)
def test_bad_values_for_real_entries_are_config_errors(registry, name, params, match):
    with pytest.raises(ConfigError, match=match):
        _registries()[registry].build(name, **params)


def test_every_numeric_parameter_of_every_entry_rejects_a_string():
    for registry in _registries().values():
        for name in registry.names():
            for p in registry.describe(name):
                if p.annotation in ("int", "float"):
                    with pytest.raises(ConfigError, match=f"{p.name}='x' is a str"):
                        registry.check(name, {p.name: "x"})
