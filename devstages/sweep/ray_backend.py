"""The Ray backend: each run is a Ray task (one CPU), on a cluster (`--address`) or on a local Ray
started for the sweep. The code travels as the task's working_dir, the run's inputs in its
payload and the finished run folder back as its return value, so no shared file system is
assumed. A task whose worker dies (a node lost) is retried once by Ray (max_retries=1)."""

from __future__ import annotations

import time
from pathlib import Path

from devstages.config.errors import InputError
from devstages.sweep import task
from devstages.sweep.local import Finished

REPO_ROOT = Path(__file__).resolve().parents[2]
EXCLUDES = ["runs/", ".git/", "**/__pycache__/", "*.egg-info/", ".pytest_cache/", "*.mcap"]


def import_ray():
    try:
        import ray  # noqa: PLC0415 - optional extra
    except ImportError:
        raise InputError("--backend", "ray", "Ray is not installed; install the extra: "
                         "pip install 'devstages[ray]'") from None
    return ray


def _runtime_env() -> dict:
    """Ship this checkout (devstages/ and robots/) to the workers when it is one; an installed
    devstages is found on the workers as installed."""
    if (REPO_ROOT / "devstages").is_dir() and (REPO_ROOT / "pyproject.toml").is_file():
        return {"working_dir": str(REPO_ROOT), "excludes": EXCLUDES}
    return {}


class RayBackend:
    name = "ray"

    def __init__(self, workers: int | None, address: str | None) -> None:
        ray = self.ray = import_ray()
        self._started_here = not ray.is_initialized()
        if self._started_here:
            options = dict(include_dashboard=False, log_to_driver=False,
                           configure_logging=False, runtime_env=_runtime_env())
            if address:
                ray.init(address=address, **options)
            else:
                ray.init(num_cpus=workers, **options)
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = min(workers, cpus) if workers else cpus
        self.address = address or "local Ray"
        self._remote = ray.remote(num_cpus=1, max_retries=1)(task.run_and_pack)
        self._running: dict = {}  # ObjectRef -> (spec, staging, started)

    def describe(self) -> str:
        return f"ray ({self.address}), {self.slots} task(s) at once"

    @property
    def running(self) -> list:
        return [entry[0] for entry in self._running.values()]

    def submit(self, spec, payload: dict, staging: Path) -> None:
        ref = self._remote.remote(payload)
        self._running[ref] = (spec, staging, time.monotonic())

    def wait(self, timeout_s: float) -> list[Finished]:
        if not self._running:
            return []
        ready, _ = self.ray.wait(list(self._running), num_returns=1, timeout=timeout_s)
        if ready:  # whatever else finished meanwhile, too
            ready, _ = self.ray.wait(list(self._running), num_returns=len(self._running),
                                     timeout=0)
        done = []
        for ref in ready:
            spec, staging, started = self._running.pop(ref)
            try:
                result = self.ray.get(ref)
            except self.ray.exceptions.RayError as exc:
                lost = isinstance(exc, (self.ray.exceptions.WorkerCrashedError,
                                        self.ray.exceptions.NodeDiedError,
                                        self.ray.exceptions.ObjectLostError))
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                done.append(Finished(spec, staging, None,
                                     round(time.monotonic() - started, 3), "",
                                     error=("lost" if lost else "task error")
                                     + f": {type(exc).__name__}: {first}"))
                continue
            task.unpack(result.pop("archive"), staging)
            done.append(Finished(spec, staging, result["exit_code"], result["wall_s"],
                                 result["host"]))
        return done

    def stop(self) -> None:
        for ref in list(self._running):
            try:
                self.ray.cancel(ref)  # KeyboardInterrupt in the task: its run stops cleanly
            except Exception:  # noqa: BLE001 - already finished
                pass
        if self._running:
            self.ray.wait(list(self._running), num_returns=len(self._running),
                          timeout=task.STOP_GRACE_S)
        self._running.clear()

    def close(self) -> None:
        if self._running:
            self.stop()
        if self._started_here:
            self.ray.shutdown()
