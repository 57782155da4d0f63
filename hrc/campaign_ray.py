"""Campaign runs as Ray tasks: on a local Ray instance, or on a cluster.

Each run is one task (:func:`hrc.campaign_play.play_run`), one CPU each.
Its wall bound is the run's own (the task kills its ``hrc run`` process at
``--wall-bound`` and reports a hang).  The retry policy:

- a worker lost to the cluster (its process killed, its node gone) is a
  system failure: Ray runs the task again, up to ``MAX_RETRIES`` times
  (``max_retries``), and the run's record says how many attempts it took;
  only if every attempt is lost does the run count as ``worker_lost``
  (never as a crash);
- a run that crashes inside (``hrc run`` exits without a summary) is a
  crash, returned by the task like any other outcome, never retried;
- an exception in the task's own code is not retried either
  (``retry_exceptions=False``) and counts as a crash, with its message.

Locally ``ray.init`` starts an instance with at most the machine's CPUs
(``--jobs`` caps it), no dashboard and no usage statistics; with an
address it joins that cluster, whose nodes must have this project
installed (``./scripts/install.sh``, then ``ray start`` from its .venv).
Ray is imported only here, so ``hrc run`` never pays for it.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterable, Iterator
from contextlib import contextmanager

from .campaign_judge import CRASH, WORKER_LOST, RunRecord
from .campaign_play import RunPlan, play_run
from .stopping import SIGNALS

#: times a run is started again after its worker was lost
MAX_RETRIES = 3
LOCAL = "local"


def start_ray(address: str, cpus: int):
    """``ray`` connected to ``address`` (``local``: a new local instance of ``cpus`` CPUs); whether we started it."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    import ray

    if ray.is_initialized():
        return ray, False
    with _our_signal_handlers():
        if address == LOCAL:
            ray.init(num_cpus=max(1, min(cpus, os.cpu_count() or 1)), include_dashboard=False, log_to_driver=False,
                     configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
    return ray, True


@contextmanager
def _our_signal_handlers():
    """Ray's core puts its own SIGTERM handler in the driver (it logs and dies, and the finished runs are never
    tallied); ours (hrc.stopping's, or the benchmark's) come back once it has started."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.getsignal(signum) for signum in SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if handler is not None:
                signal.signal(signum, handler)


def _task(ray):
    """The remote task, made once per process (Ray needs ``ray`` imported to make it)."""
    global _REMOTE
    if _REMOTE is None:
        _REMOTE = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(_play_task)
    return _REMOTE


_REMOTE = None


def _play_task(plan: RunPlan, index: int) -> dict:
    return play_run(plan, index).to_json()


class RayRuns:
    """Plays runs as Ray tasks and hands back each record as it finishes."""

    def __init__(self, plan: RunPlan, address: str = LOCAL, cpus: int = 1) -> None:
        self.plan = plan
        self.ray, self.owned = start_ray(address, cpus)
        self.pending: dict = {}

    def play(self, indices: Iterable[int]) -> Iterator[RunRecord]:
        ray = self.ray
        task = _task(ray)
        self.pending = {task.remote(self.plan, index): index for index in indices}
        while self.pending:
            ready, _ = ray.wait(list(self.pending), num_returns=1)
            for ref in ready:
                index = self.pending.pop(ref)
                yield self._record(ref, index)

    def _record(self, ref, index: int) -> RunRecord:
        from ray.exceptions import RayTaskError

        try:
            return RunRecord.from_json(self.ray.get(ref))
        except RayTaskError as err:
            return self._lost(index, CRASH, f"the task raised: {str(err).strip().splitlines()[-1][:300]}")
        except self.ray.exceptions.RayError as err:
            return self._lost(index, WORKER_LOST, f"lost {MAX_RETRIES + 1} workers: {type(err).__name__}")

    def _lost(self, index: int, outcome: str, reason: str) -> RunRecord:
        return RunRecord(index, str(self.plan.scenario_path(index)), ["unknown"], {}, outcome=outcome, reason=reason,
                         attempts=MAX_RETRIES + 1 if outcome == WORKER_LOST else 1)

    def stop(self) -> None:
        """Cancel what has not finished (its runs die with their workers) and let go of a local instance."""
        for ref in list(self.pending):
            self.ray.cancel(ref, force=True)
        self.pending = {}
        if self.owned:
            self.ray.shutdown()
