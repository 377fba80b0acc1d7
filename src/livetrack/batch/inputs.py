"""The inputs of an archive run: video files, image-sequence folders, globs, synthetic scenes.

One job: turn the command line's INPUTS into an ordered list of
:class:`ArchiveInput`, each with a unique output name.  A folder that holds
images (or a CDnet ``input/`` folder) is one image sequence; any other folder
is searched for videos and image sequences below it.  This module implements
no paper.
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from livetrack.errors import ConfigError
from livetrack.io.sources import IMAGE_EXTENSIONS, natural_key

#: file suffixes taken as videos when a folder is searched
VIDEO_EXTENSIONS = frozenset({".avi", ".mp4", ".mkv", ".mov", ".m4v", ".mpg", ".mpeg", ".webm",
                              ".wmv", ".flv", ".ts", ".mts", ".mjpeg", ".mjpg", ".h264", ".264"})
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class ArchiveInput:
    """One input of an archive run.

    Attributes
    ----------
    source : str
        What :func:`livetrack.io.sources.open_source` opens (a path or a ``synth:`` spec).
    name : str
        The output folder's name (``DIR/<name>/``) and the camera id of its events.
    """

    source: str
    name: str


def _is_sequence(folder: Path) -> bool:
    """A folder of frames: it holds images, or a CDnet ``input/`` folder that does."""
    for f in (folder, folder / "input"):
        if f.is_dir() and any(p.suffix.lower() in IMAGE_EXTENSIONS and not p.name.startswith(".")
                              for p in f.iterdir()):
            return True
    return False


def _walk(folder: Path) -> list[Path]:
    """Videos and image-sequence folders below ``folder``, in natural order."""
    if _is_sequence(folder):
        return [folder]
    found: list[Path] = []
    for entry in sorted(folder.iterdir(), key=natural_key):
        if entry.name.startswith("."):
            continue
        if entry.is_dir():
            found.extend(_walk(entry))
        elif entry.suffix.lower() in VIDEO_EXTENSIONS:
            found.append(entry)
    return found


def _expand(spec: str) -> list[tuple[Path | str, Path | None]]:
    """``(input, root it was found under)`` pairs of one INPUTS word."""
    if spec == "synth" or spec.startswith("synth:"):
        return [(spec, None)]
    path = Path(spec).expanduser()
    if path.is_dir():
        found = _walk(path)
        if not found:
            raise ConfigError(f"{spec}: folder holds no videos ({', '.join(sorted(VIDEO_EXTENSIONS)[:6])}"
                              ", ...) and no image sequences; pass videos or folders of frames")
        return [(p, path if p != path else None) for p in found]
    if path.is_file():
        return [(path, None)]
    if glob.has_magic(spec):
        matches = sorted((Path(p) for p in glob.glob(os.path.expanduser(spec), recursive=True)),
                         key=natural_key)
        out: list[tuple[Path | str, Path | None]] = []
        for m in matches:
            if m.is_dir():
                out.extend((p, None) for p in _walk(m))
            elif m.suffix.lower() in VIDEO_EXTENSIONS or m.suffix.lower() not in IMAGE_EXTENSIONS:
                out.append((m, None))
        if not out:
            raise ConfigError(f"{spec}: glob matches no videos or folders; check the pattern")
        return out
    raise ConfigError(f"{spec}: no such file or folder; check the path")


def _name(item: Path | str, root: Path | None) -> str:
    if isinstance(item, str):
        text = item.removeprefix("synth").lstrip(":") or "default"
        return "synth-" + _UNSAFE.sub("-", text.replace("=", "")).strip("-")
    rel = item.relative_to(root) if root is not None else Path(item.name)
    parts = [*rel.parent.parts, rel.stem if item.is_file() else rel.name]
    return _UNSAFE.sub("-", "__".join(parts)).strip("-") or "input"


def find_inputs(specs: Sequence[str] | Iterable[str]) -> list[ArchiveInput]:
    """The inputs named by ``specs``, each once, with unique output names.

    Parameters
    ----------
    specs : sequence of str
        Video files, folders (searched for videos and image sequences), globs,
        or ``synth:...`` scene specs.

    Returns
    -------
    list of ArchiveInput
        In the order given (natural order within a folder or glob); an input
        named twice appears once; names that collide get ``-2``, ``-3``, ...

    Raises
    ------
    ConfigError
        When a spec matches nothing, or no spec is given.

    Examples
    --------
    >>> [i.name for i in find_inputs(["synth:seed=1", "synth:seed=2", "synth:seed=1"])]
    ['synth-seed1', 'synth-seed2']
    """
    specs = list(specs)
    if not specs:
        raise ConfigError("no INPUTS; give video files, folders of videos or frames, or globs")
    seen: set[str] = set()
    names: set[str] = set()
    out: list[ArchiveInput] = []
    for spec in specs:
        for item, root in _expand(str(spec)):
            source = item if isinstance(item, str) else str(Path(item).resolve())
            if source in seen:
                continue
            seen.add(source)
            base = name = _name(item, root)
            k = 2
            while name in names:
                name, k = f"{base}-{k}", k + 1
            names.add(name)
            out.append(ArchiveInput(source, name))
    return out
