"""The local executor: the jobs in this process (one worker), or in spawned worker processes."""

from __future__ import annotations

import multiprocessing as mp
import signal
import threading

_state: dict = {}


def _init(init, args, ignore_sigint: bool) -> None:
    if ignore_sigint:  # a terminal's Ctrl-C reaches the pool too: the driver alone stops it, by terminate()
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    _state["state"] = init(*args)


def _call(task):
    fn, job = task
    return fn(_state["state"], job)


class LocalPool:
    def __init__(self, workers: int, init, init_args: tuple, jobs: int):
        self.workers = max(1, min(workers, jobs))
        self.init, self.init_args = init, init_args
        self._pool = None
        self._state = None

    def __enter__(self):
        if self.workers == 1:
            self._state = self.init(*self.init_args)
            return self
        ctx = mp.get_context("spawn")  # no PyBullet or torch state shared across a fork
        # workers start with SIGINT ignored (inherited across exec), so none is hit before its initializer runs
        main = threading.current_thread() is threading.main_thread()  # only the main thread may set handlers
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            self._pool = ctx.Pool(self.workers, initializer=_init, initargs=(self.init, self.init_args, True))
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        return self

    def imap_unordered(self, fn, jobs):
        if self._pool is None:
            for job in jobs:
                yield fn(self._state, job)
            return
        yield from self._pool.imap_unordered(_call, [(fn, job) for job in jobs])

    def __exit__(self, kind, exc, tb):
        if self._pool is None:
            close = getattr(self._state, "close", None)
            if close is not None:
                close()
            return False
        if kind is None:
            self._pool.close()
        else:
            self._pool.terminate()
        self._pool.join()
        return False
