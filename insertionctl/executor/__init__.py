"""Where a stage's independent jobs run: this machine's processes, or a Ray cluster.

A job is a picklable function applied to a worker's state, which is built once per worker
(a cell, and for an evaluation its policy) by a picklable `init`. Every result comes back to
the driver, which alone writes files; so the jobs' outputs are the same on either executor,
and a cluster needs no shared file system.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from insertionctl.errors import EXIT_UNAVAILABLE, InsertionctlError
from insertionctl.files import BadInput

KINDS = ("local", "ray")
INSTALL_HINT = "pip install -e '.[ray]'"


class ClusterUnavailable(InsertionctlError):
    """The Ray cluster at the given address cannot be joined."""

    exit_code = EXIT_UNAVAILABLE


@dataclass(frozen=True)
class Executor:
    """`local`: `workers` processes here (1: in this process; None: the caller's default). `ray`:
    a Ray cluster, joined at `address` (default RAY_ADDRESS, else a local instance is started);
    `workers` None: one per CPU the cluster has."""

    kind: str = "local"
    workers: int | None = 1
    address: str | None = None

    @property
    def is_ray(self) -> bool:
        return self.kind == "ray"


LOCAL = Executor()


def make_executor(kind: str | None, workers: int | None = None, address: str | None = None) -> Executor:
    """The executor a command's options ask for; BadInput (one line, exit 2) for an unknown
    kind, a Ray address without Ray, or Ray not installed."""
    kind = kind or "local"
    if kind not in KINDS:
        raise BadInput(f"--executor: {kind!r} is not local or ray")
    if workers is not None and workers < 1:
        raise BadInput(f"--workers: must be 1 or more (got {workers})")
    if kind == "local":
        if address:
            raise BadInput("--ray-address: only with --executor ray")
        return Executor("local", workers)  # None: the caller's default (a recipe's count, or 1)
    import importlib.util

    if importlib.util.find_spec("ray") is None:
        raise BadInput(f"--executor ray: Ray is not installed; install it with {INSTALL_HINT}")
    return Executor("ray", workers, address or os.environ.get("RAY_ADDRESS") or None)


def worker_pool(executor: Executor, init, init_args: tuple, jobs: int, cpus: float = 1.0):
    """A context manager giving a pool (`imap_unordered(fn, jobs)`) of at most `jobs` workers,
    each holding `init(*init_args)`; `cpus` is what one worker asks a cluster for."""
    if executor.is_ray:
        from insertionctl.executor.ray_cluster import RayPool

        return RayPool(executor, init, init_args, jobs, cpus)
    from insertionctl.executor.local import LocalPool

    return LocalPool(executor.workers or 1, init, init_args, jobs)
