"""Product types: values one stage learns and later stages use (saved in products/ and the log).

Their interfaces are documented in docs/products.md. An installed package registers more under
the entry-point group `devstages.products`; a 'package.module:Class' names one directly."""

from __future__ import annotations

from devstages.core import plugins

# name -> "module:Class"; each class has `kind`, `save(path) -> Path`, classmethod `load(path)`.
PRODUCT_TYPES: dict[str, str] = {
    "arm_head_map": "devstages.learning.arm_head_map:ArmHeadMap",
    "near_space_map": "devstages.perception.near_space_map:NearSpaceMap",
    "claims": "devstages.metrics.claims:ClaimsTable",
    "image_jacobian": "devstages.control.broyden:JacobianMemory",
    "task_description": "devstages.imitation.task_description:TaskDescription",
}


def _product_contract(cls) -> list[str]:
    from devstages.core.contract import product_contract_problems

    return product_contract_problems(cls)


REGISTRY = plugins.Registry("product type", plugins.PRODUCT_GROUP, PRODUCT_TYPES,
                            _product_contract)


def product_sources() -> dict:
    """name -> [Source, ...] (the one in use first): built-ins, then installed entry points."""
    return REGISTRY.sources()


def resolve_product(name: str):
    """(product class, Source) for a registered name or 'package.module:Class'; KeyError when
    unknown, PluginError (one line) when it does not import or breaks the product contract."""
    return REGISTRY.resolve(name)


def product_class(name: str, table: dict | None = None):
    """The product class for `name`: from `table` (name -> "module:Class" or class) when given,
    else the registered types (built-in, entry points) or a 'package.module:Class' name."""
    if table is None:
        return resolve_product(name)[0]
    return plugins.load_target(table[name])
