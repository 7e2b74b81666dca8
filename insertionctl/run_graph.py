"""`run` on a cluster: the stages of every task and seed at once, each as soon as the stages it
reads have finished.

The driver holds one thread per stage, which mostly waits; the cluster decides how many run
at a time, since each stage's workers (and each training's CPUs and GPU) wait for free
resources there. Keys, `stage.json` and the cache are the sequential run's (`pipeline.run_stage`).
"""

from __future__ import annotations

import threading
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait

from insertionctl.executor import Executor
from insertionctl.pipeline import RunContext, run_stage


def _after(needs, stop: threading.Event, fn, *args):
    for need in needs:
        need.result()  # a failed input fails this stage with the same error
    if stop.is_set():
        raise KeyboardInterrupt
    return fn(*args)


def execute_all(plans, console, progress_factory, cell, executor: Executor) -> list:
    """[(target, rows)] for `plans` ([(RunTarget, stages)]). The first error (or Ctrl-C) stops
    the stages still running, as Ctrl-C stops a stage: what they finished is kept."""
    from insertionctl.executor.ray_cluster import CANCEL, connect

    connect(executor)
    CANCEL.clear()
    futures: dict = {}
    order = []
    with ThreadPoolExecutor(max_workers=sum(len(stages) for _, stages in plans)) as pool:
        for i, (target, stages) in enumerate(plans):
            ctx = RunContext(target.spec, target.recipe, {s.name: s for s in stages}, progress_factory, cell, executor,
                             console)
            prefix = f"{target.folder}: " if len(plans) > 1 else ""
            for s in stages:
                needs = [futures[(i, n)] for n in s.needs]
                futures[(i, s.name)] = pool.submit(_after, needs, CANCEL, run_stage, s, ctx, console, prefix)
                order.append((i, s.name))
        try:
            while True:
                done, pending = wait(futures.values(), timeout=0.5, return_when=FIRST_EXCEPTION)
                failed = [f for f in done if f.exception() is not None]
                if failed or not pending:
                    break
        except KeyboardInterrupt:
            CANCEL.set()
            raise
        if failed:
            CANCEL.set()
    errors = [futures[k].exception() for k in order if futures[k].exception() is not None]
    if errors:  # the first real error, not the interruptions it caused
        raise next((e for e in errors if not isinstance(e, KeyboardInterrupt)), errors[0])
    return [(target, [futures[(i, s.name)].result() for s in stages]) for i, (target, stages) in enumerate(plans)]
