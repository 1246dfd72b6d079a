"""A least-recently-used cache, the one class behind every cache of built objects.

Built NLPs, traced OCP functions, derived BVPs, compiled re-integrators and mapped
functions: sweeps reuse a handful at a time while a long session may create many."""

from __future__ import annotations

import collections
from typing import Any, Hashable

__all__ = ["LRUCache"]


class LRUCache:
    """A mapping that keeps its ``size`` most recently used entries.

    Parameters
    ----------
    size : int
        The most entries kept (>= 1); putting one more drops the least recently used.

    Examples
    --------
    >>> c = LRUCache(2)
    >>> c.put("a", 1); c.put("b", 2); c.get("a")
    1
    >>> c.put("c", 3)          # "b" was used least recently
    >>> "b" in c, len(c)
    (False, 2)
    """

    def __init__(self, size: int):
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise ValueError(f"`size` must be an integer >= 1, got {size!r}")
        self.size = size
        self._data: collections.OrderedDict = collections.OrderedDict()

    def get(self, key: Hashable, default: Any = None) -> Any:
        """The value under ``key`` (now the most recently used), else ``default``."""
        try:
            self._data.move_to_end(key)
        except KeyError:
            return default
        return self._data[key]

    def put(self, key: Hashable, value: Any) -> None:
        """Store ``value`` under ``key`` as the most recently used entry."""
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.size:
            self._data.popitem(last=False)

    def clear(self) -> None:
        self._data.clear()

    def __contains__(self, key: Hashable) -> bool:
        return key in self._data

    def __len__(self) -> int:
        return len(self._data)
