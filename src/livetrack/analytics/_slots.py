"""Per-track state of an analytics step as numpy arrays indexed by a track-slot map.

One job: give every live track id a row ("slot") in a set of state arrays, so a step
updates the state of all reported tracks with a few vectorised operations
(``arrays[slots] = ...``) instead of a Python loop over tracks.  A slot is allocated on
an id's first sight (its rows set to the fill values) and released when the track ends;
the arrays double in length when full.  No paper: plumbing.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class SlotState:
    """State arrays with one row per live track id.

    Parameters
    ----------
    fields : dict
        ``name -> (tail_shape, dtype, fill)``: each becomes an attribute holding a
        ``(capacity, *tail_shape)`` array; a new slot's row is set to ``fill``.
    capacity : int
        Initial number of rows.

    Examples
    --------
    >>> st = SlotState({"count": ((), np.int64, 0)}, capacity=2)
    >>> s = st.slots([7, 9, 11])
    >>> st.count[s] += 1
    >>> st.slots([9]).tolist() == [int(s[1])], st.capacity, st.release(9), st.find(9)
    (True, 4, 1, None)
    """

    def __init__(self, fields: dict[str, tuple[tuple[int, ...], Any, Any]], capacity: int = 32) -> None:
        self._fields = dict(fields)
        self.capacity = int(capacity)
        self._slot: dict[int, int] = {}
        self._free = list(range(self.capacity - 1, -1, -1))
        self.ids = np.full(self.capacity, -1, np.int64)  # the id in each slot, -1 when free
        for name, (tail, dtype, fill) in self._fields.items():
            setattr(self, name, np.full((self.capacity, *tail), fill, dtype))

    def __len__(self) -> int:
        return len(self._slot)

    def slots(self, ids: list[int]) -> np.ndarray:
        """``(N,)`` slots of ``ids`` (a list of ints), allocating those seen for the first time."""
        get = self._slot.get
        out = [get(i, -1) for i in ids]
        if -1 in out:
            for k, tid in enumerate(ids):
                if out[k] == -1:
                    out[k] = self._allocate(tid)
        return np.array(out, np.intp)

    def find(self, track_id: int) -> int | None:
        """The slot of ``track_id``, or None."""
        return self._slot.get(track_id)

    def live(self) -> np.ndarray:
        """Slots in use, in allocation-independent (slot) order."""
        return np.flatnonzero(self.ids >= 0)

    def release(self, track_id: int) -> int | None:
        """Free the slot of ``track_id`` (its rows are reset on the next allocation)."""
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
        for name, (_, _, fill) in self._fields.items():
            getattr(self, name)[slot] = fill
        return slot

    def _grow(self) -> None:
        old = self.capacity
        self.capacity = 2 * old
        self.ids = np.concatenate([self.ids, np.full(old, -1, np.int64)])
        for name, (tail, dtype, fill) in self._fields.items():
            grown = np.full((self.capacity, *tail), fill, dtype)
            grown[:old] = getattr(self, name)
            setattr(self, name, grown)
        self._free.extend(range(self.capacity - 1, old - 1, -1))


def box_list(box: np.ndarray) -> list[float]:
    """A box as ``[x1, y1, x2, y2]`` Python floats rounded to 0.01 pixel (event data)."""
    return [round(float(v), 2) for v in box]
