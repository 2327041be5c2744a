"""`python -m devstages ...`: the CLI from whatever checkout is on sys.path (a worktree too)."""

from devstages.cli import entry_point

entry_point()
