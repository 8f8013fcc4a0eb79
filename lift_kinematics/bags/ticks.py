"""The node's ticks between the set-points a bag holds: how many the recorder may have lost.

The node publishes one set-point at each tick of its stream's timer, stamped with the tick's
instant. The timer's ticks lie on a grid of its period (rcl's timer keeps its next call on
the grid): each tick comes at or after its grid instant, late by less than a period, and a
tick late by more than a period skips the grid instants it missed (a loaded node: the
node's own loss, which no recorder can bring back). So consecutive ticks' stamps lie more
than ``(m - 1)`` periods apart when ``m`` grid instants separate them, and between two
consecutive set-points of a bag ``step`` ns apart at most ``ceil(step / period) - 1`` ticks
were published and lost, or skipped. The node reads a tick's stamp in its callback, after
rcl's timer call: on a wall clock a stamp may lie later than that by a part of a period
(seen on a far host's bag: three ticks within 8.2 ms at 100 Hz), so a step that is not a
whole number of periods (not sim time) is given half a period more: at most
``ceil((step + period / 2) / period) - 1`` ticks.

The period is taken from the stamps, around each step (the :data:`NEIGHBOURS` steps before
and after: a stream's rate may change), as the median of the steps each divided by its
multiple of the period, the multiples told from the median of the steps
(:func:`tick_periods`). Skipped and lost ticks lengthen steps to about a multiple of the
period, so they do not move it (a median of every step rose from 10 ms to 14.3 ms on a far
host's bag of a node whose timer skipped a quarter of its ticks). A stream whose stamps
step by exactly one period (sim time) has room for no lost tick between them; one whose
ticks jitter (real time) has room for one where a step is longer than the period.
"""

import warnings

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

NEIGHBOURS = 50  # steps either side of a step whose steps give the stream's period there
# Rounds of telling the steps' multiples again from the period (a median of every step is
# too long a period where many ticks are skipped or lost: two rounds left too long a one on
# a bag of a node that skipped 30 % of its ticks, late by up to 0.9 of a period).
ROUNDS = 3


def medians(values, first, end):
    """Return, for each i, the median of values[i + first : i + end] (NaNs and outside skipped).

    NaN where that window holds no value.
    """
    width = end - first
    padded = np.concatenate([np.full(width, np.nan), values, np.full(width, np.nan)])
    windows = sliding_window_view(padded, width)[width + first:width + first + values.size]
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)  # an all-NaN window gives NaN
        return np.nanmedian(windows, axis=1)


def tick_periods(stamps):
    """Return the stream's period (ns) at each step between consecutive ``stamps`` (ns).

    A first estimate, the smaller of the medians of the NEIGHBOURS steps before and after,
    tells each step's multiple of the period (the nearest whole one, at least 1); the period
    is then the median of the steps each divided by its multiple (the NEIGHBOURS steps before
    and after and the step itself), ROUNDS times, each round's multiples told from the
    period before. Whole ns, rounded down; the step itself where it has no
    neighbours.

    :return: int64 array, one less long than ``stamps``
    """
    steps = np.diff(np.asarray(stamps, dtype=np.int64))
    if steps.size == 0:
        return steps
    values = steps.astype(np.float64)
    period = np.fmin(medians(values, -NEIGHBOURS, 0), medians(values, 1, NEIGHBOURS + 1))
    for _ in range(ROUNDS):
        period = medians(values / np.maximum(np.rint(values / period), 1.0), -NEIGHBOURS,
                         NEIGHBOURS + 1)
    period = np.where(np.isnan(period), values, np.floor(period))
    return np.maximum(period, 1.0).astype(np.int64)


def lost_tick_room(stamps):
    """Return how many ticks may lie between each two consecutive ``stamps`` (ns, increasing).

    :return: int64 array, one less long than ``stamps``
    """
    steps = np.diff(np.asarray(stamps, dtype=np.int64))
    periods = tick_periods(stamps)
    # A stamp is read after rcl's timer call: on a wall clock it may lie up to half a period
    # beyond "late by less than a period" (seen: three ticks within 8.2 ms at 100 Hz).
    slack = np.where(steps % periods == 0, 0, periods // 2)
    return np.maximum(-(-(steps + slack) // periods) - 1, 0)


def missing_ticks(stamps):
    """Return about how many ticks the stamps (ns, increasing) of one run of the node lack.

    The stamps' span in periods, less the steps (skipped by the node's timer or lost by the
    recorder; a tick's lateness, less than a period, and the period's error over the span
    make it about: within 10-30 % on bags of a 100 Hz node on a loaded machine, whose
    ticks were late by up to a period).
    """
    steps = np.diff(np.asarray(stamps, dtype=np.int64))
    if steps.size == 0:
        return 0
    return max(int(np.rint(np.sum(steps / tick_periods(stamps)))) - steps.size, 0)
