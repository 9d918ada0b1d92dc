"""Images the app draws (the atlas, the QR code), as HTML that carries their alt text.

viser's own image element renders an ``<img>`` without one; an ``<img>`` in an HTML
element of the panel has the text a screen reader reads instead of the picture.
"""

from __future__ import annotations

import base64
import struct
import zlib
from html import escape

import numpy as np

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB image (height x width x 3) as a PNG file."""
    height, width, _ = rgb.shape
    rows = np.hstack((np.zeros((height, 1), np.uint8), np.ascontiguousarray(rgb, np.uint8).reshape(height, -1)))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8 bits a channel, RGB, no interlace
    pixels = zlib.compress(rows.tobytes())
    return PNG_SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", pixels) + _chunk(b"IEND", b"")


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def image_html(rgb: np.ndarray, alt: str) -> str:
    """An ``<img>`` of ``rgb`` with the text ``alt``, as wide as the panel allows."""
    data = base64.b64encode(png(rgb)).decode("ascii")
    return (
        f'<img src="data:image/png;base64,{data}" alt="{escape(alt, quote=True)}"'
        ' style="max-width:100%;height:auto;display:block;margin:0 auto 0.5em"/>'
    )
