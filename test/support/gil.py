"""Whether a call releases the GIL: another thread's ticks counted while it runs."""

import threading
import time

TICK_S = 0.0005  # s the other thread sleeps between its stamps
# Stamps needed in the call's second half: holding the GIL, a call still lets one through
# (at its return the interpreter hands the GIL over before the caller's next line runs).
RELEASED_TICKS = 3


def ticks_in_second_half(call):
    """Run ``call()`` while another thread stamps time.perf_counter() every TICK_S.

    Return (stamps in the second half of the call, the call's duration in s, its return).
    """
    stamps, running, stop = [], threading.Event(), threading.Event()

    def ticking():
        running.set()
        while not stop.is_set():
            stamps.append(time.perf_counter())
            time.sleep(TICK_S)
    thread = threading.Thread(target=ticking)
    thread.start()
    running.wait()
    start = time.perf_counter()
    result = call()
    end = time.perf_counter()
    stop.set()
    thread.join()
    return sum(1 for t in stamps if 0.5 * (start + end) < t < end), end - start, result


def assert_runs_without_the_gil(call, tries=3):
    """Assert that another thread ran in the second half of ``call()``; return its result.

    Up to ``tries`` calls (a loaded machine may not schedule the other thread in one); a
    call that holds the GIL lets at most one tick through in every one of them.
    """
    seen = []
    for _ in range(tries):
        ticks, duration, result = ticks_in_second_half(call)
        seen.append(f'{ticks} in {duration * 1e3:.1f} ms')
        if ticks >= RELEASED_TICKS:
            return result
    raise AssertionError(f'ticks of another thread in the second half of each call: {seen} '
                         f'(>= {RELEASED_TICKS} when it releases the GIL)')
