"""The Ray backend: each run is a Ray task (one CPU), on a cluster (`--address`) or on a local Ray
started for the sweep. The code travels as the task's working_dir, the run's inputs in its
payload and the finished run folder back as its return value, so no shared file system is
assumed. A task whose worker dies (a node lost, the OOM killer) is submitted once more (by us,
not by Ray's max_retries, so the record says which runs lost a worker and why)."""

from __future__ import annotations

import os
import time
from pathlib import Path

from devstages.config.errors import InputError
from devstages.sweep import task
from devstages.sweep.local import Finished

REPO_ROOT = Path(__file__).resolve().parents[2]
EXCLUDES = ["runs/", ".git/", "**/__pycache__/", "*.egg-info/", ".pytest_cache/", "*.mcap"]
RETRIES_AFTER_LOST_WORKER = 1
# the errors that mean the task's worker (or its node) died, not that the task failed
LOST_WORKER_ERRORS = ("WorkerCrashedError", "NodeDiedError", "ObjectLostError",
                      "OutOfMemoryError", "LocalRayletDiedError")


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
        # our excludes replace Ray's defaults (which only say '.git' is skipped, at length)
        os.environ.setdefault("RAY_OVERRIDE_RUNTIME_ENV_DEFAULT_EXCLUDES", "")
        return {"working_dir": str(REPO_ROOT), "excludes": EXCLUDES}
    return {}


def check_reachable(address: str, timeout_s: float = 3.0) -> None:
    """A cluster address that nothing answers is bad input now, not after Ray's own minutes of
    retrying ('auto' and other non host:port forms are left to Ray)."""
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise InputError("--address", address, f"nothing answers there ({exc.strerror or exc})"
                         "; is the Ray head running (ray start --head)?") from None


class RayBackend:
    name = "ray"

    def __init__(self, workers: int | None, address: str | None) -> None:
        ray = self.ray = import_ray()
        self._started_here = not ray.is_initialized()
        if address:
            check_reachable(address)
        if self._started_here:
            options = dict(include_dashboard=False, log_to_driver=False,
                           configure_logging=False, runtime_env=_runtime_env())
            try:
                if address:
                    ray.init(address=address, **options)
                else:
                    ray.init(num_cpus=workers, **options)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                raise InputError("--address" if address else "--backend", address or "ray",
                                 f"cannot start or reach Ray: {type(exc).__name__}: "
                                 f"{first}") from None
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.slots = min(workers, cpus) if workers else cpus
        self.address = address or "local Ray"
        self._remote = ray.remote(num_cpus=1, max_retries=0)(task.run_and_pack)
        self._lost_errors = tuple(getattr(ray.exceptions, name) for name in LOST_WORKER_ERRORS
                                  if hasattr(ray.exceptions, name))
        self._running: dict = {}  # ObjectRef -> (spec, payload, staging, started, lost)
        self.notices: list[str] = []  # for the progress lines: a lost worker, a retry

    def describe(self) -> str:
        return f"ray ({self.address}), {self.slots} task(s) at once"

    @property
    def running(self) -> list:
        return [entry[0] for entry in self._running.values()]

    def submit(self, spec, payload: dict, staging: Path, lost: tuple[str, ...] = ()) -> None:
        ref = self._remote.remote(dict(payload, scratch=True))
        self._running[ref] = (spec, payload, staging, time.monotonic(), lost)

    def wait(self, timeout_s: float) -> list[Finished]:
        if not self._running:
            return []
        ready, _ = self.ray.wait(list(self._running), num_returns=1, timeout=timeout_s)
        if ready:  # whatever else finished meanwhile, too
            ready, _ = self.ray.wait(list(self._running), num_returns=len(self._running),
                                     timeout=0)
        done = []
        for ref in ready:
            spec, payload, staging, started, lost = self._running.pop(ref)
            wall_s = round(time.monotonic() - started, 3)
            try:
                result = self.ray.get(ref)
            except self.ray.exceptions.RayError as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                why = f"{type(exc).__name__}: {first}"
                if isinstance(exc, self._lost_errors) and self.address == "local Ray":
                    task.remove_abandoned_scratch()  # the dead worker's, here
                if not isinstance(exc, self._lost_errors):
                    done.append(Finished(spec, staging, None, wall_s, "",
                                         error=f"task error: {why}", lost_workers=lost,
                                         task_attempts=len(lost) + 1))
                elif len(lost) < RETRIES_AFTER_LOST_WORKER:
                    self.notices.append(f"{spec.run_id}: its worker was lost after "
                                        f"{wall_s:.1f} s ({why}); running it once more")
                    self.submit(spec, payload, staging, lost + (why,))
                else:
                    done.append(Finished(spec, staging, None, wall_s, "",
                                         error=f"lost: {why}", lost_workers=lost + (why,),
                                         task_attempts=len(lost) + 1))
                continue
            task.unpack(result.pop("archive"), staging)
            done.append(Finished(spec, staging, result["exit_code"], result["wall_s"],
                                 result["host"], task_dir=result.get("task_dir"),
                                 lost_workers=lost, task_attempts=len(lost) + 1,
                                 started_unix_s=result.get("started_unix_s")))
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

    def kill(self) -> None:
        """Force-cancel every running task now (a second Ctrl-C): Ray kills their workers."""
        for ref in list(self._running):
            try:
                self.ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001 - already finished
                pass
        self._running.clear()

    def close(self) -> None:
        if self._running:
            self.stop()
        if self._started_here:
            self.ray.shutdown()
            if self.address == "local Ray":  # its workers ran here: what a killed one left
                task.remove_abandoned_scratch()
