"""Pickling of the small records that cross from a worker process to the server every frame."""

from __future__ import annotations

from dataclasses import fields
from typing import Any, TypeVar

T = TypeVar("T")


def pickled_by_fields(cls: type[T]) -> type[T]:
    """Pickle the dataclass ``cls`` as its constructor's arguments: a slotted dataclass's own pickling restores
    its state field by field through `dataclasses.fields`, which costs more to load."""
    names = tuple(f.name for f in fields(cls))  # type: ignore[arg-type]

    def reduce(self: T) -> tuple[type[T], tuple[Any, ...]]:
        return cls, tuple(getattr(self, name) for name in names)

    cls.__reduce__ = reduce  # type: ignore[method-assign, assignment]
    return cls
