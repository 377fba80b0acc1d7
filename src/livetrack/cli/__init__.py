"""The ``livetrack`` command: parses and dispatches, nothing else.

The options of every sub-command are defined in :mod:`livetrack.cli.arguments`
and the command tree in :mod:`livetrack.cli.parser`, importing only the light
registries, so ``livetrack --help`` imports neither numpy nor OpenCV.  Each
sub-command runs a handler ``"livetrack.apps.<module>:<function>"`` imported
when that command runs.  A :class:`~livetrack.errors.LivetrackError` becomes
one line on stderr and exit code 2; Ctrl-C exits with 130; any other exception
is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Callable, Sequence

from livetrack.cli.parser import COMMANDS, build_parser
from livetrack.errors import LivetrackError

__all__ = ["COMMANDS", "build_parser", "load_handler", "main"]


def load_handler(target: str) -> Callable[[argparse.Namespace], int]:
    """Import ``"package.module:function"`` and return the function."""
    module_name, _, attr = target.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``livetrack`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: the handler's (0 on success), 2 for a ``LivetrackError``
        (after one ``livetrack: error: ...`` line on stderr), 130 on Ctrl-C.
        A usage error exits from argparse with code 2.
    """
    # FFmpeg and OpenCV print their own C-level complaints on corrupt input; the CLI
    # reports one line of its own instead (set these variables to see them).
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "FATAL")
    args = build_parser().parse_args(argv)
    try:
        return int(load_handler(args.handler)(args) or 0)
    except LivetrackError as exc:
        print(f"livetrack: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("livetrack: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
