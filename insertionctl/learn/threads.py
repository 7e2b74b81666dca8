"""torch's CPU thread count, set by what runs now rather than left by what ran before.

`torch.set_num_threads` is process-wide. An evaluation sets one thread for batch-1 inference,
and a training after it in the same process (`run` over several tasks or seeds) would
otherwise inherit that one thread: slower, and summing in another order than the same
training run alone, so its weights would differ from that run's.
"""

from __future__ import annotations

import torch

STARTUP_THREADS = torch.get_num_threads()  # torch's own choice, read before any of ours


def use_threads(threads: int) -> None:
    """`threads` CPU threads for torch; 0: as many as torch chose at start-up (all cores)."""
    torch.set_num_threads(threads or STARTUP_THREADS)
