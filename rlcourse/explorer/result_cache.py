"""Results already computed, kept in memory to be shown again at once.

Training is seeded, so the same settings give the same result, bit for bit:
going back to a setting needs no training. Keys are
:func:`rlcourse.experiment.result_key`'s.

Example:
    >>> cache = ResultCache(max_bytes=100)
    >>> cache.put("a", b"x" * 60, size=60)
    >>> cache.put("b", b"y" * 60, size=60)  # over 100 bytes: "a" goes
    >>> cache.get("a") is None, cache.get("b")[:2], cache.bytes
    (True, b'yy', 60)
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable
from typing import Any

from rlcourse.core.validation import check_int

#: The memory an explorer's cache may hold: about 40 MountainCar results of
#: 40 x 40 bins and 10,000 episodes, or 130 of the CartPole preset.
MAX_CACHE_BYTES = 32 * 2**20


class ResultCache:
    """At most ``max_bytes`` of values, the least recently used forgotten first
    (an LRU cache).

    Args:
        max_bytes: The bound on the sum of the values' stated sizes. A value
            larger than it is not kept at all.

    Attributes:
        bytes: The sizes of the values held now, summed.
    """

    def __init__(self, max_bytes: int = MAX_CACHE_BYTES) -> None:
        self.max_bytes = check_int("max_bytes", max_bytes, minimum=0)
        self._items: OrderedDict[Hashable, tuple[Any, int]] = OrderedDict()
        self.bytes = 0

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: Hashable) -> Any:
        """The value under ``key`` (now the most recently used), or None."""
        if key not in self._items:
            return None
        self._items.move_to_end(key)
        return self._items[key][0]

    def put(self, key: Hashable, value: Any, size: int) -> None:
        """Keep ``value`` (of ``size`` bytes) under ``key``, forgetting old ones."""
        size = check_int("size", size, minimum=0)
        if key in self._items:
            self.bytes -= self._items.pop(key)[1]
        if size > self.max_bytes:
            return
        while self.bytes + size > self.max_bytes:
            self.bytes -= self._items.popitem(last=False)[1][1]
        self._items[key] = (value, size)
        self.bytes += size
