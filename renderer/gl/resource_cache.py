"""A per-context cache of GPU copies of plain-data objects (meshes, textures).

Entries are keyed by the object's identity and die with it: when the object is
garbage collected its GL objects are queued, and released on the next
:meth:`ResourceCache.collect`, which the renderer calls with the context current.
"""

from __future__ import annotations

import weakref
from typing import Callable, Generic, TypeVar

T = TypeVar("T")


class ResourceCache(Generic[T]):
    def __init__(self, create: Callable[[object], T]):
        self._create = create
        self._entries: dict[int, T] = {}
        self._finalizers: dict[int, weakref.finalize] = {}
        self._dead: list[T] = []
        self.uploads = 0  # how many GPU copies were ever made

    def get(self, obj) -> T:
        key = id(obj)
        entry = self._entries.get(key)
        if entry is None:
            entry = self._create(obj)
            self._entries[key] = entry
            self.uploads += 1
            # The finalizer holds the cache only weakly, so a closed renderer's cache is
            # not kept alive by the (possibly long-lived) objects it once drew.
            self._finalizers[key] = weakref.finalize(obj, _forget, weakref.ref(self), key)
        return entry

    def _forget(self, key: int) -> None:
        self._finalizers.pop(key, None)
        entry = self._entries.pop(key, None)
        if entry is not None:
            self._dead.append(entry)

    def collect(self) -> int:
        """Release the GL objects of entries whose object no longer exists."""
        dead, self._dead = self._dead, []
        for entry in dead:
            entry.release()
        return len(dead)

    def __len__(self) -> int:
        return len(self._entries)

    def release(self) -> None:
        self.collect()
        # Taken out first: releasing allocates, a garbage collection may then finalize
        # an object of ours, and its _forget must not change the dicts being walked.
        entries, self._entries = self._entries, {}
        finalizers, self._finalizers = self._finalizers, {}
        for finalizer in finalizers.values():
            finalizer.detach()
        for entry in entries.values():
            entry.release()


def _forget(cache_ref, key: int) -> None:
    cache = cache_ref()
    if cache is not None:
        cache._forget(key)
