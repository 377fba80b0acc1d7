"""Tests of livetrack.analytics._slots: the track-slot map, its working set and row cache."""

from __future__ import annotations

import numpy as np

from livetrack.analytics._slots import SlotState, rows_in
from livetrack.types import Tracks, TrackState


def test_working_set_is_written_back_when_the_ids_change():
    st = SlotState(
        {"n": ((), np.int64, 0), "v": ((2,), np.float64, -1.0)},
        shared={"big": ((3,), np.int64, 7)},
        capacity=2,
    )
    r = st.rows_for([5, 6])
    r.n = r.n + 1
    r.v[0] = [1.0, 2.0]
    assert st.rows_for([5, 6]) is r  # same ids: same working set, nothing gathered
    r2 = st.rows_for([6, 5, 9])  # written back, then gathered in the new order
    assert r2.n.tolist() == [1, 1, 0] and r2.v[1].tolist() == [1.0, 2.0]
    assert r2.v[2].tolist() == [-1.0, -1.0] and st.capacity == 4
    assert st.big[r2.slots].tolist() == [[7, 7, 7]] * 3
    slot = st.find(5)  # flushes: the slot arrays are up to date
    assert st.n[slot] == 1
    st.release(5)
    r3 = st.rows_for([10])  # reuses the freed slot, with fresh values
    assert r3.slots.tolist() == [slot] and r3.n.tolist() == [0] and len(st) == 3
    assert sorted(st.ids[st.live()].tolist()) == [6, 9, 10]


def test_rows_in_answers_per_state_set_and_frame():
    codes = Tracks.codes
    t = Tracks(
        np.zeros((4, 4)),
        id=[1, 2, 3, 4],
        state=codes(
            [TrackState.TRACKING, TrackState.RECOVERY, TrackState.LOCKING, TrackState.TRACKING]
        ),
    )
    tracking, recovery = 1, 2
    ids, rows = rows_in(t, (tracking,))
    assert ids == [1, 4] and rows.tolist() == [0, 3]
    assert rows_in(t, (tracking, recovery))[0] == [1, 2, 4]
    same = Tracks(np.zeros((3, 4)), id=[7, 8, 9])  # all tracking
    assert rows_in(same, (tracking,)) == ([7, 8, 9], None)
    assert rows_in(same, (recovery,))[0] == []
    assert rows_in(Tracks.empty(), (tracking,))[0] == []
