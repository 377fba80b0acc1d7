"""Tests of livetrack.io.images: decoding with the decoder's own complaints captured."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from livetrack.errors import DatasetError, SourceError
from livetrack.io.images import read_image


def _jpeg(path, cut: bool = False):
    data = cv2.imencode(".jpg", np.random.default_rng(0).integers(0, 255, (24, 32, 3),
                                                                  dtype=np.uint8))[1].tobytes()
    path.write_bytes(data[: len(data) // 2] if cut else data)
    return path


def test_a_good_image_decodes_and_descriptor_2_is_given_back(tmp_path, capfd):
    before = os.fstat(2).st_ino
    image = read_image(_jpeg(tmp_path / "a.jpg"))
    assert image.shape == (24, 32, 3) and os.fstat(2).st_ino == before
    os.write(2, b"still stderr\n")
    assert capfd.readouterr().err == "still stderr\n"


def test_a_cut_jpeg_is_one_error_and_nothing_on_stderr(tmp_path, capfd):
    with pytest.raises(SourceError, match=r"b\.jpg: cannot be read as an image \(corrupt: "
                                          r"Premature end of JPEG file\); replace"):
        read_image(_jpeg(tmp_path / "b.jpg", cut=True))
    assert capfd.readouterr().err == ""  # libjpeg's own line was captured


def test_not_an_image_names_the_file_with_the_callers_error(tmp_path):
    (tmp_path / "c.png").write_bytes(b"plain text")
    with pytest.raises(DatasetError, match=r"c\.png: cannot be read as an image \(corrupt or "
                                           r"not an image\); re-download"):
        read_image(tmp_path / "c.png", error=DatasetError, fix="re-download")
    with pytest.raises(DatasetError, match="missing.png"):
        read_image(tmp_path / "missing.png", cv2.IMREAD_GRAYSCALE, error=DatasetError)
