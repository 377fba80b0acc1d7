"""Tests of livetrack._lazy: the PEP 562 helper behind the lazy package names."""

import pytest

from livetrack._lazy import lazy_exports


def test_lazy_exports_load_cache_and_refuse_unknown_names():
    namespace: dict = {"existing": 1}
    getattr_, dir_ = lazy_exports("pkg", namespace, {"dumps": "json", "missing": "json"})
    import json

    assert getattr_("dumps") is json.dumps and namespace["dumps"] is json.dumps
    with pytest.raises(AttributeError, match="module 'pkg' has no attribute 'other'"):
        getattr_("other")
    with pytest.raises(AttributeError):  # listed, but the module lacks it: still an AttributeError
        getattr_("missing")
    assert dir_() == ["dumps", "existing", "missing"]
