"""The near_space_map product file is plain JSON: a margin not computed (NaN) is written as null
and read back as NaN, so the file opens in any JSON reader and saves the same bytes again."""

import json
import math

from devstages.perception.near_space_map import MappedObject, NearSpaceMap


def _object(margin: float) -> MappedObject:
    return MappedObject(id=0, colour="red", rgb=(200.0, 30.0, 30.0), shape="sphere",
                        head_coords=(0.1, -0.4, 0.2), head_rad=(0.0, 0.3),
                        eyes_rad=(0.0, 0.1, 0.1),
                        position_m=(0.3, -0.1, 0.8), apparent_size_px=9.0, size_m=0.05,
                        reachable=False, reach_margin=margin)


def test_a_margin_not_computed_round_trips_as_null(tmp_path):
    product = NearSpaceMap([_object(float("nan")), _object(-0.02)])
    path = product.save(tmp_path / "near_space_map.json")
    text = path.read_text()
    assert "NaN" not in text
    data = json.loads(text)  # strict JSON
    assert data["objects"][0]["reach_margin"] is None and data["objects"][1]["reach_margin"] == -0.02
    again = NearSpaceMap.load(path)
    assert math.isnan(again.objects[0].reach_margin) and again.objects[1].reach_margin == -0.02
    assert again.save(tmp_path / "again.json").read_text() == text
