"""psmc.run and psmc.design_gains release the GIL (docs/python.md).

The proof that cannot be flaky: while a run (or a design) computes in another thread, the main
thread keeps executing Python; with the GIL held it would stall for the whole computation. The
timing measurement (marked serial: ctest python_serial runs it alone, RUN_SERIAL) checks that
two runs in two threads finish faster than one after the other."""
import hashlib
import os
import statistics
import threading
import time

import pytest

import psmc

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
STEP = os.path.join(SRC, "scenarios", "step.yaml")


def longest_stall(work):
    """Runs work() in a thread; returns (the thread's lifetime, the longest interval in which the
    main thread executed no Python while it lived, iterations of the main thread meanwhile)."""
    thread = threading.Thread(target=work)
    t0 = time.perf_counter()
    thread.start()
    last, stall, n = t0, 0.0, 0
    while thread.is_alive():
        now = time.perf_counter()
        stall = max(stall, now - last)
        last = now
        n += 1
    thread.join()
    return time.perf_counter() - t0, stall, n


def test_the_main_thread_runs_python_during_a_run():
    box = {}
    life, stall, n = longest_stall(lambda: box.setdefault("r", psmc.run(STEP, ["duration=6"])))
    assert box["r"].status == "ok"
    # holding the GIL, the C++ run (most of the thread's life) would be one stall
    assert life > 0.02
    assert stall < 0.5 * life, (life, stall)
    assert n > 100


def test_the_main_thread_runs_python_during_a_design():
    robot = psmc.Robot.load(os.path.join(SRC, "models", "compact4.urdf"), os.path.join(SRC, "models", "compact4.yaml"))
    box = {}
    life, stall, n = longest_stall(lambda: box.setdefault("d", psmc.design_gains(robot, poses=4)))
    assert box["d"].ok
    assert life > 0.02
    assert stall < 0.5 * life, (life, stall)
    assert n > 100


def serial_and_threaded(work):
    """Wall times of work() twice one after the other and twice in two threads."""
    t0 = time.perf_counter()
    work()
    work()
    serial = time.perf_counter() - t0
    ts = [threading.Thread(target=work) for _ in range(2)]
    t0 = time.perf_counter()
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return serial, time.perf_counter() - t0


@pytest.mark.serial
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_finish_faster_than_one_after_the_other():
    """Medians of 5 interleaved measurements, up to 3 attempts. The control: hashing a buffer
    (hashlib releases the GIL) in the same pattern shows whether the machine had two cores free
    at the time; when it did not (another job on the machine), the measurement says nothing and
    the test is skipped; the GIL itself is proved released by the tests above."""
    sets = ["duration=10"]
    run = lambda: psmc.run(STEP, sets)  # noqa: E731
    buf = bytes(8 << 20)
    run()  # warm-up
    t0 = time.perf_counter()
    hashlib.sha256(buf).digest()
    n_hash = max(1, round(0.05 / (time.perf_counter() - t0)))  # about as long as one run
    hash_work = lambda: [hashlib.sha256(buf).digest() for _ in range(n_hash)]  # noqa: E731
    attempts = []
    for _ in range(3):
        runs, hashes = [], []
        for _ in range(5):
            runs.append(serial_and_threaded(run))
            hashes.append(serial_and_threaded(hash_work))
        ratio = statistics.median(t / s for s, t in runs)
        control = statistics.median(t / s for s, t in hashes)
        s_ms = statistics.median(s for s, _ in runs) * 1e3
        t_ms = statistics.median(t for _, t in runs) * 1e3
        attempts.append((ratio, control))
        print(f"two runs of the 10 s step: {s_ms:.1f} ms one after the other, {t_ms:.1f} ms in two threads "
              f"(ratio {ratio:.2f}; hashing: {control:.2f})")
        if ratio < 0.9:
            return
    # the lenient bound missed on every attempt: a failure if the machine had two free cores then
    free = [a for a in attempts if a[1] < 0.75]
    if not free:
        pytest.skip(f"no two free cores during the measurement (threaded/serial of hashing: {attempts})")
    assert not free, f"two threads were not faster than one after the other (threaded/serial, hashing): {attempts}"
