"""Exclusive resources (an arm): a leaf runs only while it holds its own."""

from __future__ import annotations


class ResourceLocks:
    """Who holds which resource; granting is explicit, never by timing."""

    def __init__(self) -> None:
        self._holders: dict[str, str] = {}

    def holder(self, resource: str) -> str | None:
        return self._holders.get(resource)

    def acquire(self, resource: str, owner: str) -> bool:
        current = self._holders.get(resource)
        if current is not None and current != owner:
            return False
        self._holders[resource] = owner
        return True

    def release(self, resource: str, owner: str) -> None:
        if self._holders.get(resource) == owner:
            del self._holders[resource]
