"""`devstages look` writes both eye images and an overview, and times a stereo render."""

from pathlib import Path

import matplotlib.image
import numpy as np

from devstages.sim.look import look
from devstages.sim.scene_config import ImageConfig, OverviewCameraConfig, SceneConfig

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def test_look_writes_pngs_and_times_render(tmp_path):
    scene = SceneConfig(image=ImageConfig(width_px=64, height_px=48),
                        overview_camera=OverviewCameraConfig(width_px=80, height_px=60))
    figures = look(scene, BALTAZAR, seed=0, out_dir=tmp_path)
    for name, shape in (("left_eye", (48, 64)), ("right_eye", (48, 64)), ("overview", (60, 80))):
        path = tmp_path / f"{name}.png"
        assert figures[f"{name}_png"] == str(path)
        image = matplotlib.image.imread(path)
        assert image.shape[:2] == shape
        assert np.std(image[:, :, :3]) > 0.02  # not blank
    assert 0 < figures["render_ms_per_stereo_pair"] < 1000
