# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Leak checks for the C extensions: the same work, round after round."""

import gc
import tracemalloc


def growth_over_rounds(work, rounds=8):
    """
    Return how many bytes more are traced after ``rounds`` more rounds of work.

    Two warm-up rounds fill caches first; a reference leaked per call then
    shows as growth proportional to the rounds (tracemalloc sees PyObject
    allocations made in C too).
    """
    def one_round():
        work()
        gc.collect()
        return tracemalloc.get_traced_memory()[0]

    tracemalloc.start()
    try:
        one_round()
        before = one_round()
        for _ in range(rounds):
            after = one_round()
    finally:
        tracemalloc.stop()
    return after - before
