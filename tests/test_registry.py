import pytest

from livetrack.errors import ConfigError
from livetrack.registry import Registry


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
