"""Eye images in the log: PNG (lossless, foxglove.CompressedImage) or rgb8 (foxglove.RawImage).

PNG keeps every pixel, so `replay --verify` and image analysis read back exactly what the robot
saw, at a fraction of the raw size. Pillow (a dependency of matplotlib) does the coding.
"""

from __future__ import annotations

import base64
import io

import numpy as np
from PIL import Image

FORMATS = ("png", "raw")
SCHEMA_NAMES = {"png": "foxglove.CompressedImage", "raw": "foxglove.RawImage"}
PNG_COMPRESS_LEVEL = 6  # zlib level: 9 is ~2x slower for ~3 % fewer bytes on eye images


def encode_png(rgb: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB").save(
        buf, format="PNG", compress_level=PNG_COMPRESS_LEVEL)
    return buf.getvalue()


def decode_image(message: dict) -> np.ndarray:
    """(H, W, 3) uint8 RGB from a logged foxglove.CompressedImage or RawImage (rgb8) message."""
    data = base64.b64decode(message["data"])
    if "format" in message:
        with Image.open(io.BytesIO(data)) as image:
            return np.asarray(image.convert("RGB"), dtype=np.uint8).copy()
    if message.get("encoding") != "rgb8":
        raise ValueError(f"unsupported RawImage encoding {message.get('encoding')!r}")
    h, w, step = int(message["height"]), int(message["width"]), int(message["step"])
    rows = np.frombuffer(data, dtype=np.uint8).reshape(h, step)
    return rows[:, :w * 3].reshape(h, w, 3).copy()
