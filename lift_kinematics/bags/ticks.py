"""The node's ticks between the set-points a bag holds: how many the recorder may have lost.

The node publishes one set-point at each tick of its stream's timer, stamped with the tick's
instant; the timer fires at most once a period (a tick late by more than a period skips the
ticks it missed), so consecutive ticks' stamps lie at least a period apart on the timer's
grid, each late by less than a period. Between two consecutive set-points of a bag whose
stamps are ``step`` ns apart, then, at most ``ceil(step / period) - 1`` ticks were published
and lost. The period is taken from the stamps (the smaller of the medians of the
:data:`NEIGHBOURS` steps before and after: a stream's rate may change), so a stream whose
stamps step by exactly one period (sim time) has room for no lost tick between them; one
whose ticks jitter (real time) has room for one where a step is longer than the period.
"""

import warnings

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

NEIGHBOURS = 50  # steps either side of a step whose median is the stream's period there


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

    The smaller median of the NEIGHBOURS steps before and after (whole ns, rounded down),
    the step itself where it has no neighbours.

    :return: int64 array, one less long than ``stamps``
    """
    steps = np.diff(np.asarray(stamps, dtype=np.int64))
    if steps.size == 0:
        return steps
    values = steps.astype(np.float64)
    period = np.fmin(medians(values, -NEIGHBOURS, 0), medians(values, 1, NEIGHBOURS + 1))
    period = np.where(np.isnan(period), values, np.floor(period))
    return np.maximum(period, 1.0).astype(np.int64)


def lost_tick_room(stamps):
    """Return how many ticks may lie between each two consecutive ``stamps`` (ns, increasing).

    :return: int64 array, one less long than ``stamps``
    """
    steps = np.diff(np.asarray(stamps, dtype=np.int64))
    return np.maximum(-(-steps // tick_periods(stamps)) - 1, 0)
