"""Error types of livetrack.

Library code never prints or exits: it raises one of these with a message that
names the input and says what to do.  The CLI turns them into one line on
stderr and exit code 2; any other exception is a bug.
"""

from __future__ import annotations


class LivetrackError(Exception):
    """Base class of every error livetrack raises on purpose."""


class SourceError(LivetrackError):
    """A frame source cannot be opened or read (missing file, corrupt video, dropped stream)."""


class ConfigError(LivetrackError):
    """A parameter, option or configuration file is invalid."""


class ModelError(LivetrackError):
    """A model (file or algorithm) cannot be built, loaded or applied."""


class DatasetError(LivetrackError):
    """A benchmark dataset folder is missing files or has malformed ground truth."""


class OutputError(LivetrackError):
    """An output cannot be written (folder not writable, disk full, read-only file system)."""
