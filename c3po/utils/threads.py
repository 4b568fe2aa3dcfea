"""Torch intra-op thread count, set for a block and restored after it.

Much of c3po runs many small tensor ops (kinematics of a few joints, MLPs of a few hundred units).
There one intra-op thread is faster than several, and on a shared 2-core machine several threads
spin against other processes and can be ten or more times slower (measured here).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch


@contextlib.contextmanager
def torch_threads(count: int | None) -> Iterator[None]:
    """Run the block with ``count`` torch threads (``None``: unchanged), then restore the count."""
    previous = torch.get_num_threads()
    if count is not None and count != previous:
        torch.set_num_threads(count)
    try:
        yield
    finally:
        if torch.get_num_threads() != previous:
            torch.set_num_threads(previous)
