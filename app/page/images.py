"""Images the app draws (the atlas, the QR code), as HTML that carries their alt text.

viser's own image element renders an ``<img>`` without one; an ``<img>`` in an HTML
element of the panel has the text a screen reader reads instead of the picture.
"""

from __future__ import annotations

import base64
import io
from html import escape

import numpy as np
from PIL import Image


def png(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB image (height x width x 3) as a PNG file (Pillow)."""
    out = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, np.uint8), "RGB").save(out, format="PNG")
    return out.getvalue()


def image_html(rgb: np.ndarray, alt: str) -> str:
    """An ``<img>`` of ``rgb`` with the text ``alt``, as wide as the panel allows."""
    return png_html(png(rgb), alt)


def png_html(data: bytes, alt: str) -> str:
    """An ``<img>`` of the PNG file ``data`` with the text ``alt``, as wide as the panel allows."""
    encoded = base64.b64encode(data).decode("ascii")
    return (
        f'<img src="data:image/png;base64,{encoded}" alt="{escape(alt, quote=True)}"'
        ' style="max-width:100%;height:auto;display:block;margin:0 auto 0.5em"/>'
    )
