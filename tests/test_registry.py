"""One Registry mechanism behind the stage table and the product types, and the old import
paths of what moved (the plugin contract of docs/writing-a-stage.md)."""

import pytest

from devstages.core import plugins, products
from devstages.core.plugins import PluginError, Registry
from devstages.stages import registry


class Good:
    ok = True


class Bad:
    ok = False


def _contract(cls):
    return [] if getattr(cls, "ok", False) else ["it is not ok"]


GOOD = f"{__name__}:Good"
BAD = f"{__name__}:Bad"


@pytest.fixture
def reg():
    return Registry("widget", "devstages.test-widgets-none", {"good": GOOD, "bad": BAD},
                    _contract)


def test_the_shipped_table_is_built_in_and_run_time_entries_say_so(reg):
    reg.table["late"] = Good  # registered at run time, as tests and labs do
    sources = reg.sources()
    assert [s.origin for s in sources["good"]] == ["built-in"]
    assert [s.origin for s in sources["late"]] == ["registered at run time"]
    assert reg.in_use() == {"good": GOOD, "bad": BAD, "late": Good}


def test_resolve_checks_the_contract_and_load_does_not(reg):
    cls, source = reg.resolve("good")
    assert cls is Good and source.target == GOOD
    with pytest.raises(PluginError, match="widget 'bad' breaks the widget contract: it is not ok"):
        reg.resolve("bad")
    assert reg.load("bad") is Bad  # a table entry is imported as it is
    assert reg.resolve(GOOD)[1].origin == "module path"
    assert reg.load(BAD) is Bad
    with pytest.raises(KeyError):
        reg.resolve("nothing")
    with pytest.raises(KeyError):
        reg.load("nothing")


def test_a_given_table_replaces_the_registrys_own(reg):
    assert reg.resolve("x", {"x": Good})[1].origin == "given table"
    with pytest.raises(KeyError):
        reg.resolve("good", {"x": Good})
    assert reg.load("x", {"x": GOOD}) is Good
    assert reg.load("good", {"x": Good}) is Good  # not in the table: resolved among all sources


def test_stages_and_product_types_are_one_registry_each_over_their_tables(monkeypatch):
    assert isinstance(registry.REGISTRY, Registry) and registry.REGISTRY.table is registry.STAGES
    assert isinstance(products.REGISTRY, Registry)
    assert products.REGISTRY.table is products.PRODUCT_TYPES
    assert registry.REGISTRY.group == plugins.STAGE_GROUP
    assert products.REGISTRY.group == plugins.PRODUCT_GROUP
    from devstages.stages.vergence import VergenceStage

    assert registry.stage_class("vergence") is VergenceStage
    assert registry.resolve_stage("vergence")[1].origin == "built-in"
    assert registry.stage_table()["vergence"] == registry.STAGES["vergence"]
    monkeypatch.setitem(registry.STAGES, "again", VergenceStage)
    assert registry.stage_sources()["again"][0].origin == "registered at run time"
    from devstages.learning.arm_head_map import ArmHeadMap

    assert products.product_class("arm_head_map") is ArmHeadMap
    assert products.product_class("x", {"x": "devstages.learning.arm_head_map:ArmHeadMap"}) \
        is ArmHeadMap
    with pytest.raises(KeyError):
        products.resolve_product("no_such_product")


def test_old_import_paths_keep_working():
    import devstages.core.testing as old_testing
    import devstages.testing as testing
    from devstages import palette
    from devstages.core.stage import Stage, param  # the plugin contract's import
    from devstages.param import param as leaf_param
    from devstages.sim import scene_config
    from devstages.stages import grasp_bench
    from devstages.grasping import bench

    assert old_testing is testing
    assert old_testing.run_single_stage is testing.run_single_stage
    assert old_testing.SingleStageResult is testing.StageRun
    assert param is leaf_param and Stage.__module__ == "devstages.core.stage"
    assert scene_config.COLOURS is palette.COLOURS
    assert scene_config.HAND_MARKER_COLOUR == palette.HAND_MARKER_COLOUR == "magenta"
    assert scene_config.OBJECT_COLOURS is palette.OBJECT_COLOURS
    assert grasp_bench is bench
