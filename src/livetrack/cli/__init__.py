"""The ``livetrack`` command: parses and dispatches, nothing else.

The options of every sub-command are defined in :mod:`livetrack.cli.arguments`
and the command tree in :mod:`livetrack.cli.parser`, importing only the light
registries, so ``livetrack --help`` imports neither numpy nor OpenCV.  Each
sub-command runs a handler ``"livetrack.apps.<module>:<function>"`` imported
when that command runs.  A :class:`~livetrack.errors.LivetrackError` becomes
one line on stderr and exit code 2; any other exception is a bug and keeps its
traceback.  Ctrl-C, SIGTERM (how service managers stop a program) and SIGHUP
(a closed terminal) all stop a job the same way: its outputs are closed and
finalised (the video playable, ``summary.json`` written with
``"interrupted": true``) and the exit code is 128 + the signal (130, 143, 129).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence

from livetrack.cli.parser import COMMANDS, build_parser
from livetrack.errors import LivetrackError

__all__ = ["COMMANDS", "Stopped", "build_parser", "load_handler", "main"]

#: signals that stop a job like Ctrl-C does
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Stopped(KeyboardInterrupt):
    """A stop asked for by a signal: unwinds like Ctrl-C, so every job closes its outputs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _stop(signum: int, _frame: object) -> None:
    for sig in (signal.SIGINT, *STOP_SIGNALS):  # a second signal must not cut the clean-up
        signal.signal(sig, signal.SIG_IGN)
    raise Stopped(signum)


def _stop_on_signals() -> dict[int, object]:
    """Turn SIGTERM and SIGHUP into :class:`Stopped` (where nobody else handles them);
    return the handlers to put back."""
    before: dict[int, object] = {}
    if threading.current_thread() is not threading.main_thread():
        return before  # only the main thread may set handlers (and gets the signals)
    for sig in (signal.SIGINT, *STOP_SIGNALS):
        before[sig] = signal.getsignal(sig)
    for sig in STOP_SIGNALS:
        if before[sig] in (signal.SIG_DFL, None):
            signal.signal(sig, _stop)
    return before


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
        (after one ``livetrack: error: ...`` line on stderr), 128 + the signal
        on Ctrl-C (130), SIGTERM (143) or SIGHUP (129).
        A usage error exits from argparse with code 2.
    """
    # FFmpeg and OpenCV print their own C-level complaints on corrupt input; the CLI
    # reports one line of its own instead (set these variables to see them).
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "FATAL")
    args = build_parser().parse_args(argv)
    before = _stop_on_signals()
    try:
        return int(load_handler(args.handler)(args) or 0)
    except LivetrackError as exc:
        print(f"livetrack: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT)
        how = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
        print(f"livetrack: stopped by {how}; what was written so far is complete",
              file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:
        return 0
    finally:
        for sig, handler in before.items():
            if handler is not None:
                signal.signal(sig, handler)
