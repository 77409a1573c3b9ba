"""What the actuator, sensor and joint-friction models cost per control step, against the ideal plant.

Run from the repository root::

    python benchmarks/bench_hardware.py            # 31 interleaved repeats of the default 5 s run
    python benchmarks/bench_hardware.py --quick    # a few short repeats (smoke test)

Each case is the default run (``Config()``: SMC on the circle, 5 s, T_s = 1 ms, 2 RK4
substeps) with some of the plant-side groups of MODEL §11 on; ``ideal`` has every group at its
default. What is timed is ``dualarm.sim.kernel.run`` over the whole run (the inputs built once,
compile excluded), on the thread's CPU clock (``time.thread_time``): the time other
processes of a shared machine take from the core does not count, their cache traffic still
does. The repeats of all cases are interleaved, so that such load hits them alike; reported
per case: the median in microseconds per control step, the median over repeats of the ratio to
the ideal run of the same repeat, and the ratio of the fastest runs. The target: every
model on costs at most 1.2 times the ideal plant.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from dualarm import compose
from dualarm.schema import N_COLS
from dualarm.sim.inputs import prepare

TARGET_RATIO = 1.2  # [-] every model on, against every group ideal, per control step

CASES: dict[str, list[str]] = {
    "ideal": [],
    "servo (lag, envelope)": ["actuator=servo"],
    "servo_delayed + rate limit": ["actuator=servo_delayed", "actuator.rate_limit=[2000,2000,2000]"],
    "enc14 at 500 Hz, phase 0.5": ["sensor=enc14", "sensor.rate_hz=500", "sensor.phase=0.5"],
    "stribeck friction, known": ["joint_friction=stribeck"],
    "stribeck friction, unknown": ["joint_friction=stribeck", "uncertainty=friction_unknown"],
    "every model on": [
        "actuator=servo_delayed",
        "actuator.rate_limit=[2000,2000,2000]",
        "sensor=enc14",
        "sensor.rate_hz=500",
        "sensor.phase=0.5",
        "sensor.sigma=1e-4",
        "joint_friction=stribeck",
        "uncertainty=friction_unknown",
    ],  # fmt: skip
}


def measure(repeats: int, duration: float | None) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """Seconds per run of every case, shape (repeats,) each, the repeats interleaved; and each case's steps."""
    extra = [] if duration is None else [f"sim.duration={duration}"]
    preps = {name: prepare(compose([*ovs, *extra])) for name, ovs in CASES.items()}
    out = {name: np.empty(repeats) for name in CASES}
    for r in range(-1, repeats):  # -1: compile (or load the cache) and warm up, not timed
        for name, p in preps.items():
            x, aux, cstate = p.state()
            rows = np.empty((p.n, N_COLS))
            t0 = time.thread_time()
            status, _, _ = p.run(x, aux, cstate, 0, p.n, rows)
            dt = time.thread_time() - t0
            if r >= 0:
                out[name][r] = dt
            elif status != 0:
                print(f"note: {name}: the run ended early (status {status}); its time is per step run", file=sys.stderr)
    return out, {name: p.n for name, p in preps.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=31, help="timed repeats per case (default 31)")
    parser.add_argument("--duration", type=float, default=None, help="run length [s] (default 5)")
    parser.add_argument("--quick", action="store_true", help="smoke test: 3 repeats of a 0.3 s run")
    args = parser.parse_args(argv)
    repeats, duration = (3, 0.3) if args.quick else (args.repeats, args.duration)
    times, steps = measure(repeats, duration)
    base = times["ideal"] / steps["ideal"]
    print(f"{repeats} interleaved repeats; kernel.run per control step on the thread's CPU clock (median), "
          "the median ratio to ideal, and the fastest runs' ratio")  # fmt: skip
    ratios = {}
    for name, t in times.items():
        per = t / steps[name]
        ratios[name] = float(np.median(per / base))
        fastest = per.min() / base.min()
        print(f"  {name:30s} {np.median(per) * 1e6:7.3f} us   {ratios[name]:6.3f}x   fastest runs {fastest:6.3f}x")
    every = ratios["every model on"]
    verdict = "meets" if every <= TARGET_RATIO else "misses"
    print(f"every model on: {every:.3f}x the ideal plant ({verdict} the target of {TARGET_RATIO}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
