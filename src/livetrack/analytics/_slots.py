"""Per-track state of an analytics step as numpy arrays indexed by a track-slot map.

One job: give every live track id a row ("slot") in a set of state arrays, so a step
updates the state of all reported tracks with a few vectorised operations instead of a
Python loop over tracks.  A slot is allocated on an id's first sight (its rows set to the
fill values) and released when the track ends; the arrays double in length when full.

A tracker reports its tracks in the same order frame after frame (until one is born or
dies), so the state of the reported tracks is also kept as a *working set*: row-aligned
copies of the state arrays for the current list of ids (:meth:`SlotState.rows_for`).
While the list of ids stays the same the step reads and replaces those arrays directly,
with no gather or scatter; when it changes, the working set is written back to the slot
arrays and the new one gathered.  No paper: plumbing.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class Rows:
    """The working set: one attribute per state field, row-aligned with ``ids``."""

    ids: list[int]
    slots: np.ndarray
    fresh: bool  # gathered this call (False: the arrays the step left last frame)


class SlotState:
    """State arrays with one row per live track id, and a working set of the reported ones.

    Parameters
    ----------
    fields : dict
        ``name -> (tail_shape, dtype, fill)``: each becomes an attribute holding a
        ``(capacity, *tail_shape)`` array; a new slot's row is set to ``fill``.
    capacity : int
        Initial number of rows.
    shared : dict, optional
        Fields of the same form that stay out of the working set: the step reads and writes
        them through the working set's ``slots`` (state updated for every slot at once).

    Notes
    -----
    While a working set is out (:meth:`rows_for`), the slot arrays of its tracks are stale:
    :meth:`find`, :meth:`release`, :meth:`live` and :meth:`flush` write it back first, so
    reads and writes through slots stay coherent.

    Examples
    --------
    >>> st = SlotState({"count": ((), np.int64, 0)}, capacity=2)
    >>> rows = st.rows_for([7, 9, 11])
    >>> rows.count = rows.count + 1
    >>> st.rows_for([7, 9, 11]).count.tolist()  # same ids: the same working set
    [1, 1, 1]
    >>> st.rows_for([9]).count.tolist(), st.capacity, st.release(9) is not None, st.find(9)
    ([1], 4, True, None)
    """

    def __init__(
        self,
        fields: dict[str, tuple[tuple[int, ...], Any, Any]],
        capacity: int = 32,
        shared: dict[str, tuple[tuple[int, ...], Any, Any]] | None = None,
    ) -> None:
        self._fields = dict(fields)
        self._shared = dict(shared or {})
        self.capacity = int(capacity)
        self._slot: dict[int, int] = {}
        self._free = list(range(self.capacity - 1, -1, -1))
        self.ids = np.full(self.capacity, -1, np.int64)  # the id in each slot, -1 when free
        for name, (tail, dtype, fill) in {**self._fields, **self._shared}.items():
            setattr(self, name, np.full((self.capacity, *tail), fill, dtype))
        self._rows: Rows | None = None
        self._row_ids: set[int] = set()

    def __len__(self) -> int:
        return len(self._slot)

    # ------------------------------------------------------------------ working set
    def rows_for(self, ids: list[int]) -> Rows:
        """The working set of ``ids`` (a list of ints), allocating ids seen for the first time.

        The same list as the previous call returns the same :class:`Rows` object, with the
        arrays the step left in it; the step updates state by assigning new arrays (or
        writing into them).
        """
        rows = self._rows
        if rows is not None and ids == rows.ids:
            rows.fresh = False
            return rows
        self.flush()
        rows = Rows()
        s = self.slots(ids)
        for name in self._fields:
            setattr(rows, name, getattr(self, name)[s])
        rows.ids = list(ids)
        rows.slots = s
        rows.fresh = True
        self._rows = rows
        self._row_ids = set(ids)
        return rows

    def flush(self) -> None:
        """Write the working set back to the slot arrays and drop it."""
        rows = self._rows
        if rows is None:
            return
        s = rows.slots
        for name in self._fields:
            getattr(self, name)[s] = getattr(rows, name)
        self._rows = None
        self._row_ids = set()

    # ------------------------------------------------------------------ slots
    def slots(self, ids: list[int]) -> np.ndarray:
        """``(N,)`` slots of ``ids``, allocating those seen for the first time."""
        get = self._slot.get
        out = [get(i, -1) for i in ids]
        if -1 in out:
            for k, tid in enumerate(ids):
                if out[k] == -1:
                    out[k] = self._allocate(tid)
        return np.array(out, np.intp)

    def find(self, track_id: int) -> int | None:
        """The slot of ``track_id`` (its slot arrays up to date), or None."""
        if track_id in self._row_ids:
            self.flush()
        return self._slot.get(track_id)

    def live(self) -> np.ndarray:
        """Slots in use (slot arrays up to date)."""
        self.flush()
        return np.flatnonzero(self.ids >= 0)

    def release(self, track_id: int) -> int | None:
        """Free the slot of ``track_id`` (its rows are reset on the next allocation)."""
        if track_id in self._row_ids:
            self.flush()
        slot = self._slot.pop(track_id, None)
        if slot is not None:
            self.ids[slot] = -1
            self._free.append(slot)
        return slot

    def _allocate(self, track_id: int) -> int:
        if not self._free:
            self._grow()
        slot = self._free.pop()
        self._slot[track_id] = slot
        self.ids[slot] = track_id
        for name, (_, _, fill) in {**self._fields, **self._shared}.items():
            getattr(self, name)[slot] = fill
        return slot

    def _grow(self) -> None:
        old = self.capacity
        self.capacity = 2 * old
        self.ids = np.concatenate([self.ids, np.full(old, -1, np.int64)])
        for name, (tail, dtype, fill) in {**self._fields, **self._shared}.items():
            grown = np.full((self.capacity, *tail), fill, dtype)
            grown[:old] = getattr(self, name)
            setattr(self, name, grown)
        self._free.extend(range(self.capacity - 1, old - 1, -1))


def box_list(box: np.ndarray) -> list[float]:
    """A box as ``[x1, y1, x2, y2]`` Python floats rounded to 0.01 pixel (event data)."""
    return [round(v, 2) for v in np.asarray(box, np.float64).tolist()]


_EMPTY_ROWS = np.zeros(0, np.intp)
_CODES = tuple(np.int8(c) for c in range(8))  # state codes as array scalars (fast comparisons)
# the answers for the last Tracks object seen: (tracks, {codes: answer}, ids, common state);
# replaced as a whole, so a thread only ever reads the answers of its own Tracks object
_FRAME: tuple | None = None


def rows_in(tracks: Any, codes: tuple[int, ...]) -> tuple[list[int], np.ndarray | None]:
    """The ids (a list) and rows (None: all of them) of the tracks whose state code is in ``codes``.

    Every step of a frame asks the same questions of the same :class:`~livetrack.types.Tracks`
    object, so the answers are kept for the last object seen; the common frame, where every
    track has the same state, costs one comparison.
    """
    global _FRAME
    cache = _FRAME
    if cache is None or cache[0] is not tracks:
        state = tracks.state
        first = state[0] if len(state) else np.int8(-1)
        same = len(state) and not np.count_nonzero(state != first)
        cache = (tracks, {}, tracks.id.tolist(), int(first) if same else None)
        _FRAME = cache
    got = cache[1].get(codes)
    if got is None:
        if cache[3] is not None:  # every track in the same state
            got = (cache[2], None) if cache[3] in codes else ([], _EMPTY_ROWS)
        else:
            masks = cache[1]
            mask = None
            for c in codes:  # one comparison per state code and frame, shared by the code sets
                m = masks.get(c)
                if m is None:
                    m = masks[c] = tracks.state == _CODES[c]
                mask = m if mask is None else mask | m
            rows = mask.nonzero()[0]
            if len(rows) == len(mask):
                got = (cache[2], None)
            else:
                ids = cache[2]
                got = ([ids[i] for i in rows.tolist()], rows)
        cache[1][codes] = got
    return got


def merge_extras(extras: dict[str, Any], key: str, state: dict[str, Any]) -> None:
    """Put ``state`` under ``extras[key]``, beside what another step of the same kind put there.

    A camera may run one step per zone (or line), as the dashboard does so that
    editing one shape keeps the others' state; their per-frame states share one
    ``extras["zones"]`` mapping.  A single step's dict is stored as it is (no copy).
    """
    before = extras.get(key)
    extras[key] = state if not before else {**before, **state}
