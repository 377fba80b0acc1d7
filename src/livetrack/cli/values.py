"""argparse ``type=`` checks of option values: numeric ranges and ``--out`` kinds, in one place.

Every numeric option of every ``livetrack`` sub-command takes its ``type=``
from here, so a value out of range ends at parse time in one line that names
the option, the value and what is allowed::

    livetrack liveness gather: error: argument --margin: -2 is not a number >= 0

and an ``--out`` that names a file where a folder is written (or a folder where
a file is) is refused before any work starts.  Pure standard library: nothing
heavy is imported, so ``livetrack --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable

__all__ = [
    "float_range",
    "int_range",
    "non_negative_float",
    "non_negative_int",
    "out_file",
    "out_folder",
    "port",
    "positive_int",
    "probability",
]


def _bounds(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    if lo is not None and hi is not None:
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        return f"in {left}{lo:g}, {hi:g}{right}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}"
    return ""


def int_range(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer with ``lo <= value <= hi`` (either bound optional).

    Examples
    --------
    >>> int_range(1)("3")
    3
    >>> int_range(1)("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 0 is not an integer >= 1
    """
    wanted = " ".join(w for w in ("an integer", _bounds(lo, hi, False, False)) if w)

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}") from None
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise argparse.ArgumentTypeError(f"{value} is not {wanted}")
        return value

    parse.__name__ = wanted  # argparse names the type in its own messages
    return parse


def float_range(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
                hi_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number within ``[lo, hi]`` (``lo_open``/``hi_open``:
    the bound itself excluded).

    Examples
    --------
    >>> float_range(0, 1)("0.25")
    0.25
    >>> float_range(0, 1)("5")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 5 is not a number in [0, 1]
    >>> float_range(0)("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'nan' is not a number >= 0
    """
    wanted = " ".join(w for w in ("a number", _bounds(lo, hi, lo_open, hi_open)) if w)

    def parse(text: str) -> float:
        try:
            value = float(text.strip())
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not {wanted}")
        below = lo is not None and (value <= lo if lo_open else value < lo)
        above = hi is not None and (value >= hi if hi_open else value > hi)
        if below or above:
            raise argparse.ArgumentTypeError(f"{value:g} is not {wanted}")
        return value

    parse.__name__ = wanted
    return parse


#: a count of at least one (frames, repeats, crops, workers)
positive_int = int_range(1)
#: a count that may be zero (``--max-frames 0``: no frame)
non_negative_int = int_range(0)
#: a TCP port (0: any free one)
port = int_range(0, 65535)
#: a probability or score threshold
probability = float_range(0.0, 1.0)
#: a size, margin or speed that may be zero
non_negative_float = float_range(0.0)


def out_folder(text: str) -> str:
    """An argparse type: an output folder, which must not be an existing file.

    Examples
    --------
    >>> out_folder("results")
    'results'
    """
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text} is an existing file, not a folder; choose a "
                                         "folder (it is created)")
    return text


def out_file(text: str) -> str:
    """An argparse type: an output file, which must not be an existing folder.

    Examples
    --------
    >>> out_file("tracks.txt")
    'tracks.txt'
    """
    if os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text} is an existing folder, not a file; name a "
                                         "file to write (inside it, if you like)")
    return text
