"""The GIL is released while the library works, and no input crashes the interpreter."""

import subprocess
import sys
import threading
import time

import pytest

import flatsense
from compare import REPO


def test_plan_releases_the_gil():
    # While another thread plans, this one keeps running Python: no long gap between its
    # iterations inside the plan's window. With the GIL held through the solve, it could run
    # only at the window's two ends, leaving a gap as long as the solve.
    scenario = flatsense.Scenario.load("unicycle-bearing")
    for _ in range(3):
        window = {}

        def work():
            window["start"] = time.perf_counter()
            scenario.plan("as-fl-corrected")
            window["end"] = time.perf_counter()

        worker = threading.Thread(target=work)
        ticks = []
        worker.start()
        while worker.is_alive():
            ticks.append(time.perf_counter())
        worker.join()
        start, end = window["start"], window["end"]
        inside = [start] + [t for t in ticks if start < t < end] + [end]
        longest_gap = max(b - a for a, b in zip(inside, inside[1:]))
        if end - start > 0.03 and longest_gap < 0.5 * (end - start):
            return
    raise AssertionError(f"this thread stood still for {longest_gap:.3f} s of a {end - start:.3f} s plan")


def test_threads_plan_the_same_paths_as_one_thread():
    scenario = flatsense.Scenario.load("quadrotor")
    seeds = range(6)
    alone = [scenario.plan("as-fl", seed=s).control_points.tolist() for s in seeds]
    together = {}

    def work(seed):
        together[seed] = scenario.plan("as-fl", seed=seed).control_points.tolist()

    threads = [threading.Thread(target=work, args=(s,)) for s in seeds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [together[s] for s in seeds] == alone


# Throws random arrays (any shape, dtype, magnitude, NaN and infinity, degenerate paths) at
# evaluate, trajectory and plan; prints "ok N" when every one returned or raised ValueError.
FUZZ = r"""
import numpy as np
import pytest

import flatsense

rng = np.random.default_rng(12345)
calls = 0
for name in ["unicycle", "quadrotor", "car"]:
    s = flatsense.Scenario.load(name)
    L = s.spline_control_points
    good = s.plan("as").control_points
    candidates = []
    for _ in range(60):
        kind = rng.integers(8)
        if kind == 0:
            shape = tuple(int(d) for d in rng.integers(0, 9, size=rng.integers(0, 4)))
            candidates.append(rng.normal(size=shape) * 10.0)
        elif kind == 1:
            p = good + rng.normal(size=good.shape) * 10.0 ** rng.integers(-12, 6)
            p[:2] = good[:2]  # the pinned start kept: most of these can be planned from
            candidates.append(p)
        elif kind == 2:
            p = good.copy()
            p[rng.integers(L), rng.integers(2)] = rng.choice([np.nan, np.inf, -np.inf, 1e308, -1e308, 1e9, 5e-324])
            candidates.append(p)
        elif kind == 3:
            candidates.append(np.repeat(good[:1], L, axis=0))  # a path that does not move
        elif kind == 4:
            candidates.append(np.zeros((L, 2)))
        elif kind == 5:
            p = good.copy()
            p[2:] = p[1]  # stops after the second control point
            candidates.append(p)
        elif kind == 6:
            candidates.append((good * 1e6).astype(np.int64))
        else:
            candidates.append(rng.normal(size=(L, 2)).astype(rng.choice([np.float16, np.float32, np.uint8, np.int8])))
    for points in candidates:
        for call in (s.evaluate, s.trajectory, lambda p: s.plan("as-fl", initial_guess=p)):
            try:
                call(points)
            except ValueError:
                pass
            calls += 1
print("ok", calls)
"""


def test_no_input_crashes_the_interpreter():
    done = subprocess.run([sys.executable, "-c", FUZZ], capture_output=True, text=True, cwd=REPO, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split() == ["ok", str(3 * 3 * 60)], done.stdout
    assert "panicked" not in done.stderr, done.stderr[-3000:]


def test_a_panic_reaches_python_as_a_runtime_error():
    from flatsense import _flatsense

    with pytest.raises(RuntimeError, match="internal error in flatsense.*deliberate"):
        _flatsense._panic_inside("deliberate")
    # the interpreter and the module go on
    assert flatsense.Scenario.load("unicycle").name == "unicycle"
