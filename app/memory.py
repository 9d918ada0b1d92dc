"""Giving memory back after a tab closes, in the server and in its worker process."""

from __future__ import annotations

import contextlib
import ctypes
import gc


def trim_heap() -> None:
    """Hand the heap glibc keeps after frees back to the system (``malloc_trim``)."""
    with contextlib.suppress(OSError, AttributeError):  # Not glibc: nothing to trim.
        ctypes.CDLL(None).malloc_trim(0)


def release_memory() -> None:
    """Free what closed tabs left now (sessions sit in reference cycles), then hand freed heap back to the system."""
    gc.collect()
    trim_heap()
