"""devstages: a developmental-robotics experiment framework (RobotCub D5.2 pathway in pybullet)."""

import os as _os

__version__ = "0.1.0"

# One BLAS thread unless the user says otherwise: multi-threaded BLAS sums in another order, so
# the same config and seed would give different metrics on machines with different core
# counts. This takes effect only if numpy is not imported yet (the CLI imports
# devstages first; tests/conftest.py sets the same variables).
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                         "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
for _name in BLAS_THREAD_VARIABLES:
    _os.environ.setdefault(_name, "1")

# modules that moved, importable under their old paths (devstages/moved_modules.py)
from devstages.moved_modules import register as _register_moved  # noqa: E402

_register_moved({"devstages.core.testing": "devstages.testing",
                 "devstages.imitation.strip_plot": "devstages.stages.observe_task.plots"})
