"""Product types: values one stage learns and later stages use (saved in products/ and the log)."""

from __future__ import annotations

import importlib

# name -> "module:Class"; each class has `kind`, `save(path) -> Path`, classmethod `load(path)`.
PRODUCT_TYPES: dict[str, str] = {
    "arm_head_map": "devstages.learning.arm_head_map:ArmHeadMap",
    "near_space_map": "devstages.perception.near_space_map:NearSpaceMap",
    "task_description": "devstages.imitation.task_description:TaskDescription",
}


def product_class(name: str, table: dict | None = None):
    target = (table or PRODUCT_TYPES)[name]
    if not isinstance(target, str):
        return target
    module_name, _, class_name = target.partition(":")
    return getattr(importlib.import_module(module_name), class_name)
