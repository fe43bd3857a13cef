"""The GIL is released while the core works, and a Rust panic is a Python
exception, never an abort."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import arappp


class Ticker(threading.Thread):
    """Counts as fast as it can get the GIL, sleeping 1 ms between ticks."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.ticks = 0
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.is_set():
            self.ticks += 1
            time.sleep(0.001)


def ticks_during(call) -> tuple[int, float]:
    ticker = Ticker()
    ticker.start()
    time.sleep(0.05)  # let it start ticking
    before = ticker.ticks
    start = time.perf_counter()
    call()
    elapsed = time.perf_counter() - start
    during = ticker.ticks - before
    ticker.stop.set()
    ticker.join()
    return during, elapsed


def threshold(elapsed: float) -> int:
    # Released, a 1 ms ticker ticks up to once per millisecond (less on a
    # loaded machine); held for the whole call it cannot tick at all (once or
    # twice around entry and exit). 5 % of the free rate is far from both.
    return max(20, int(elapsed * 1000 / 20))


def test_other_threads_run_during_unwrap(large_bump):
    v, f = large_bump
    during, elapsed = ticks_during(lambda: arappp.unwrap(v, f, max_iterations=5, tolerance=0.0))
    # Sizing, not timing: the measurement only means something if the call
    # lasts long enough for many ticks.
    if elapsed < 0.1:
        pytest.skip(f"unwrap of {len(f)} faces took only {elapsed:.3f} s: too short to observe the GIL")
    assert during >= threshold(elapsed), (during, elapsed)


def test_the_ticker_detects_a_held_gil():
    """Control: a C-level loop that never releases the GIL (the builtin
    ``sum`` over a range checks no eval breaker) sees almost no ticks, so the
    test above can fail."""
    n = 1 << 20
    while True:  # size the loop to a measurable length
        start = time.perf_counter()
        sum(range(n))
        if time.perf_counter() - start > 0.15 or n > 1 << 32:
            break
        n *= 2
    during, elapsed = ticks_during(lambda: sum(range(n)))
    assert during < threshold(elapsed), (during, elapsed)


def test_panic_is_a_runtime_error():
    with pytest.raises(RuntimeError, match="arappp-core panicked: deliberate test panic"):
        arappp._arappp._panic_for_test("deliberate test panic")
    # The interpreter and the module are intact afterwards.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
    assert arappp.unwrap(v, [[0, 1, 2]]).metrics["flipped"] == 0


def test_concurrent_calls_from_threads(bump):
    """Several Python threads may call into the core at once (it keeps no
    global state): each gets the same answer as a lone call."""
    v, f = bump
    want = arappp.unwrap(v, f).uv
    results: list[np.ndarray] = []

    def work() -> None:
        results.append(arappp.unwrap(v, f).uv)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 4
    for r in results:
        np.testing.assert_allclose(r, want, rtol=0, atol=1e-12)
