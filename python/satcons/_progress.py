"""Progress bars that never break the run they decorate.

A bar writes to ``sys.stderr``, which a program may have set to ``None``,
closed, pointed at a closed file descriptor or at a pipe whose reader has
gone. None of that is the run's business: a bar is drawn only where
someone watches, and the first call on it that fails turns it off for good
(silently: the stream that would carry a warning is the one that failed),
while the run goes on and returns its result.
"""

from __future__ import annotations

import sys
from typing import Any, Callable, Optional


def stderr_watched() -> bool:
    """Whether ``sys.stderr`` is a terminal (``False`` where it is
    ``None``, closed, or has no working ``isatty``)."""
    stream = sys.stderr
    if stream is None:
        return False
    try:
        return bool(stream.isatty())
    except Exception:  # noqa: BLE001 - closed, or not a real stream
        return False


class SafeBar:
    """A tqdm bar whose every call is guarded: the first exception (other
    than ``KeyboardInterrupt`` and the like) disables the bar, which then
    does nothing, and is never raised."""

    __slots__ = ("bar",)

    def __init__(self, bar: Any) -> None:
        self.bar = bar

    @classmethod
    def open(cls, factory: Any, **kw: Any) -> Optional["SafeBar"]:
        """``factory(**kw)`` (a tqdm class) as a guarded bar, or ``None``
        where even opening it fails, or stderr is gone."""
        if sys.stderr is None:
            return None
        try:
            return cls(factory(file=sys.stderr, **kw))
        except Exception:  # noqa: BLE001
            return None

    def _call(self, name: str, *args: Any, **kw: Any) -> None:
        bar = self.bar
        if bar is None:
            return
        try:
            getattr(bar, name)(*args, **kw)
        except Exception:  # noqa: BLE001 - the stream failed: stop drawing, keep running
            self.off()

    def off(self) -> None:
        """Turns the bar off without another write (tqdm skips a disabled
        bar on close and on garbage collection)."""
        bar, self.bar = self.bar, None
        if bar is not None:
            try:
                bar.disable = True
            except Exception:  # noqa: BLE001
                pass

    @property
    def alive(self) -> bool:
        return self.bar is not None

    def update(self, n: float) -> None:
        self._call("update", n)

    def set_description_str(self, desc: str, refresh: bool = True) -> None:
        self._call("set_description_str", desc, refresh=refresh)

    def set_total(self, total: float) -> None:
        bar = self.bar
        if bar is not None:
            try:
                bar.total = total
            except Exception:  # noqa: BLE001
                self.off()

    def close(self) -> None:
        self._call("close")
        self.bar = None


def counting_from(factory: Any, start: float, clock: Callable[[], float]) -> Any:
    """The tqdm class ``factory`` with bars whose times count from ``start``
    (a reading of ``clock``), where the work began, rather than from when
    the bar opened: a bar that appears late says how long the work has
    taken, and its average rate (used for the time remaining until steps
    give a smoothed one) is the progress since ``start`` over that time.

    Made by overriding ``format_dict``, the hook tqdm documents for
    changing what a bar shows; every frame, the first one included, reads
    it."""

    class Bar(factory):  # type: ignore[misc, valid-type]
        @property
        def format_dict(self) -> Any:
            d = super().format_dict
            d["elapsed"] = max(0.0, clock() - start)
            d["initial"] = 0  # the rate's fallback counts from the start too
            return d

    Bar.__name__ = Bar.__qualname__ = getattr(factory, "__name__", "tqdm")
    return Bar
