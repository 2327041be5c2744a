"""An example devstages stage from outside the repo: a saccade map learned by eye babbling.

Registered for devstages by this package's entry points (pyproject.toml):
`devstages.stages: saccade_map` and `devstages.products: saccade_map`."""

__version__ = "0.1.0"
