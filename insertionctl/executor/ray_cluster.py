"""The Ray executor: a pool of actors, each holding one worker state (a cell) built once.

Results come back to the driver; a job whose actor dies (a killed process, a lost node) is
run again on a fresh actor, so each job yields exactly one result. An exception raised by
the job itself is re-raised in the driver as what it was.
"""

from __future__ import annotations

import logging
import os
import threading
from collections import deque

import ray
from ray.exceptions import RayActorError, RayTaskError

from insertionctl.executor import ClusterUnavailable, Executor

RETRIES = 3  # per job: a worker lost this many times running it fails the stage
_connect_lock = threading.Lock()
CANCEL = threading.Event()  # set by the driver: stages running in its other threads stop as on Ctrl-C


class WorkerLost(ClusterUnavailable):
    """A job's workers kept dying."""


def _check_reachable(address: str, timeout: float = 3.0) -> None:
    """Ray waits minutes for a head that is not there; a TCP connect says so in seconds."""
    import socket

    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        return  # "auto", or a form Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ClusterUnavailable(f"--ray-address {address}: no Ray cluster answers there ({exc.strerror or exc})") from None


def connect(executor: Executor) -> None:
    """Join the cluster at `executor.address`, or start a local instance (once per process)."""
    with _connect_lock:
        if ray.is_initialized():
            return
        if executor.address:
            _check_reachable(executor.address)
        try:
            # workers' own output (the simulator's banners) stays in Ray's logs, not the terminal
            ray.init(address=executor.address, include_dashboard=False, log_to_driver=False,
                     logging_level=logging.ERROR, configure_logging=True)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            where = executor.address or "a local instance"
            raise ClusterUnavailable(f"--ray-address {where}: cannot join the Ray cluster "
                                     f"({' '.join(str(exc).split())[:200]})") from None


def cluster_cpus() -> int:
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


@ray.remote
class Worker:
    def __init__(self, setup):
        init, args = setup
        self.state = init(*args)

    def run(self, fn, job):
        return fn(self.state, job)

    def pid(self) -> int:
        return os.getpid()



def unwrap(exc: RayTaskError) -> BaseException:
    """The exception the job raised, as its own class where Ray can rebuild it."""
    try:
        return exc.as_instanceof_cause()
    except Exception:  # a class Ray cannot subclass: its message, as a RuntimeError
        return RuntimeError(str(exc))


class RayPool:
    """Jobs go only to actors that have started: a stage never waits on an actor the cluster
    has not placed while its placed ones sit idle, so stages sharing a cluster cannot hold each
    other's CPUs; an actor with no job left is let go at once, freeing its CPU for the others."""

    def __init__(self, executor: Executor, init, init_args: tuple, jobs: int, cpus: float = 1.0):
        self.executor, self.cpus, self.jobs = executor, cpus, jobs
        self.setup = (init, init_args)
        self.actors: dict[int, object] = {}

    def __enter__(self):
        connect(self.executor)
        self.size = max(1, min(self.executor.workers or cluster_cpus(), self.jobs))
        self._setup = ray.put(self.setup)  # shipped once, however many actors start from it
        return self

    def _start(self, slot: int):
        self.actors[slot] = Worker.options(num_cpus=self.cpus, max_restarts=0).remote(self._setup)
        return self.actors[slot].pid.remote()  # ready once the actor holds its state

    def _stop(self, slot: int) -> None:
        actor = self.actors.pop(slot, None)
        if actor is not None:
            ray.kill(actor, no_restart=True)

    def imap_unordered(self, fn, jobs):
        pending = deque(jobs)
        lost: dict = {}  # job -> times its worker died under it
        starting = {self._start(slot): slot for slot in range(self.size)}  # ready ref -> slot
        running: dict = {}  # result ref -> (slot, job)
        failed_starts = 0

        def next_job(slot):
            if pending:
                job = pending.popleft()
                running[self.actors[slot].run.remote(fn, job)] = (slot, job)
            else:
                self._stop(slot)

        while running or (pending and starting):
            if CANCEL.is_set():
                raise KeyboardInterrupt
            ready, _ = ray.wait(list(running) + list(starting), num_returns=1, timeout=0.5)
            for ref in ready:
                if ref in starting:
                    slot = starting.pop(ref)
                    try:
                        ray.get(ref)
                    except RayActorError as exc:  # it could not build its state (or died doing so)
                        failed_starts += 1
                        if failed_starts >= RETRIES * self.size:
                            raise WorkerLost(f"Ray workers could not start: {' '.join(str(exc).split())[:300]}") from None
                        starting[self._start(slot)] = slot
                        continue
                    next_job(slot)
                    continue
                slot, job = running.pop(ref)
                try:
                    result = ray.get(ref)
                except RayActorError as exc:  # the worker died under the job: a new one runs it again
                    lost[job] = lost.get(job, 0) + 1
                    if lost[job] >= RETRIES:
                        raise WorkerLost(f"a Ray worker died {RETRIES} times running job {job!r}: "
                                         f"{' '.join(str(exc).split())[:300]}") from None
                    pending.appendleft(job)
                    self._stop(slot)
                    starting[self._start(slot)] = slot
                    continue
                except RayTaskError as exc:
                    raise unwrap(exc) from None
                next_job(slot)
                yield result
        if pending:  # every job is run or the stage fails: none may be dropped
            raise WorkerLost(f"{len(pending)} jobs were left with no Ray worker to run them")
        for slot in list(self.actors):
            self._stop(slot)

    def __exit__(self, kind, exc, tb):
        for slot in list(self.actors):
            self._stop(slot)
        return False
