"""Newest-only hand-off of values from a producer thread to a consumer thread.

A :class:`Subscription` holds at most one value: the producer's :meth:`~Subscription.put`
replaces whatever the consumer has not taken yet (counted in ``dropped``), so a
slow consumer (a browser on a slow link, a dashboard thread) sees only the newest
value and never makes the producer wait or the memory grow.  This is the
"latest value" or "mailbox of size one" pattern; it implements no paper.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Subscription(Generic[T]):
    """A one-slot mailbox: the producer overwrites, the consumer waits for something new.

    Parameters
    ----------
    on_close : callable, optional
        Called once when the subscription is closed by the consumer (the
        pipeline uses it to forget the subscriber).

    Attributes
    ----------
    dropped : int
        Values replaced before the consumer took them.
    delivered : int
        Values the consumer took.

    Examples
    --------
    >>> sub = Subscription()
    >>> for i in range(3):
    ...     sub.put(i)
    >>> sub.get(timeout=0), sub.dropped
    (2, 2)
    >>> sub.get(timeout=0) is None  # nothing new
    True
    """

    def __init__(self, on_close: Callable[[Subscription[T]], None] | None = None) -> None:
        self._cond = threading.Condition()
        self._value: T | None = None
        self._fresh = False
        self._closed = False
        self._on_close = on_close
        self.dropped = 0
        self.delivered = 0

    def put(self, value: T) -> None:
        """Offer the newest value (never blocks; replaces an untaken one)."""
        with self._cond:
            if self._closed:
                return
            if self._fresh:
                self.dropped += 1
            self._value = value
            self._fresh = True
            self._cond.notify_all()

    def get(self, timeout: float | None = None) -> T | None:
        """The newest value not yet taken, waiting up to ``timeout`` seconds for one.

        Returns ``None`` on timeout, or once the subscription is closed and
        nothing new is left.
        """
        with self._cond:
            if not self._fresh and not self._closed:
                self._cond.wait_for(lambda: self._fresh or self._closed, timeout)
            if not self._fresh:
                return None
            self._fresh = False
            self.delivered += 1
            value, self._value = self._value, None
            return value

    @property
    def closed(self) -> bool:
        """True once the producer finished or the consumer unsubscribed."""
        return self._closed

    def close(self) -> None:
        """End the subscription: the producer has finished (a waiting :meth:`get` returns)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def unsubscribe(self) -> None:
        """The consumer leaves: close and tell the producer to stop offering values."""
        self.close()
        callback, self._on_close = self._on_close, None
        if callback is not None:
            callback(self)

    def __iter__(self) -> Iterator[T]:
        """Every value the consumer manages to take, until the subscription closes."""
        while True:
            value = self.get()
            if value is None:
                if self._closed:
                    return
                continue
            yield value
