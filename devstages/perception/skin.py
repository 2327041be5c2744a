"""The colour model of skin: how the eyes find a demonstrator's bare hand in an image.

Skin is matched by chroma (hue and saturation, not brightness) within a brightness band, so the
hand is found in shade and in light; blurred and with a small least area, so a few noisy pixels
are no hand; the lowest blob, since a forearm enters the image from below the hand."""

SKIN_MODEL = dict(max_chroma_distance=0.03, min_brightness_ratio=0.65, max_brightness_ratio=1.15,
                  blur_px=3, min_area_px=3, pick="lowest")
