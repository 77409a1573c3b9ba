"""Cost of the friction-limited grasp: this checkout's step loop against an earlier revision's.

    python benchmarks/bench_friction.py [--baseline 12403db] [--rounds 7] [--runs 15]

Issue 11 asks that the Coulomb cone (stick-slip contacts, four more states, the return
mapping at every RK4 substep, the controller called through a function pointer) cost at
most 10 % per step. The baseline is the last revision with the fixed tangential spring
(``12403db``): it is checked out into a temporary git worktree and timed in its own
processes, with its own numba cache.

Each round starts one process per revision, alternating, and each process times
``--runs`` default runs (``dualarm.simulate(Config())``: 5 s, 5,001 control steps, two RK4
substeps each), reporting the median of its compiled loop's wall time (``SimResult.wall_time``;
the first, compiling run is left out). The figure is the median over rounds, per
revision, and their ratio; also the fastest run of each revision over all rounds (the
least disturbed one: the loop is deterministic, so noise only ever adds time). On this
shared 2-core machine a single median moves by 10-20 % with the load; alternating the
processes round by round puts both revisions under the same load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SNIPPET = """
import statistics, sys
from dualarm import Config, simulate
simulate(Config())  # compile or load the cache
walls = [simulate(Config()).wall_time for _ in range({runs})]
print(1e3 * statistics.median(walls), 1e3 * min(walls))
"""


def time_revision(src: Path, runs: int) -> tuple[float, float]:
    """Median and fastest kernel wall time [ms] of ``runs`` default runs, in a fresh process importing ``src``."""
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", SNIPPET.format(runs=runs)], capture_output=True, text=True,
                          env=env, cwd=src.parent)  # fmt: skip
    if proc.returncode != 0:
        raise SystemExit(f"timing {src} failed:\n{proc.stderr[-3000:]}")
    med, fastest = proc.stdout.strip().splitlines()[-1].split()
    return float(med), float(fastest)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", default="12403db", help="git revision with the fixed tangential spring")
    parser.add_argument("--rounds", type=int, default=7, help="alternating rounds (one process per revision each)")
    parser.add_argument("--runs", type=int, default=15, help="timed runs per process")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="dualarm-baseline-") as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), args.baseline],
                       check=True, capture_output=True)  # fmt: skip
        try:
            base, cur = [], []
            print(f"compiling both revisions' kernels (first round; {args.baseline} and this checkout)...", flush=True)
            time_revision(tree / "src", 1)
            time_revision(ROOT / "src", 1)
            for r in range(args.rounds):
                pair = [(tree / "src", base), (ROOT / "src", cur)]
                if r % 2:
                    pair.reverse()
                for src, into in pair:
                    into.append(time_revision(src, args.runs))
                print(f"round {r + 1}/{args.rounds}: baseline {base[-1][0]:.2f} ms, this checkout {cur[-1][0]:.2f} ms"
                      f" (fastest {base[-1][1]:.2f}, {cur[-1][1]:.2f})", flush=True)  # fmt: skip
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True)
    b, c = statistics.median(m for m, _ in base), statistics.median(m for m, _ in cur)
    bf, cf = min(f for _, f in base), min(f for _, f in cur)
    steps = 5001
    print(f"\ndefault 5 s run ({steps} control steps), median over {args.rounds} rounds of per-process medians:")
    print(f"  baseline {args.baseline} (fixed tangential spring): {b:.2f} ms  ({1e3 * b / steps:.2f} us/step)")
    print(f"  this checkout (friction cone, stick-slip):      {c:.2f} ms  ({1e3 * c / steps:.2f} us/step)")
    ratios = [x[0] / y[0] for x, y in zip(cur, base, strict=True)]
    print(f"  ratio this / baseline: {c / b:.3f} (per round: {min(ratios):.3f}-{max(ratios):.3f}); target <= 1.10")
    print(f"  fastest run of all rounds: baseline {bf:.2f} ms, this checkout {cf:.2f} ms, ratio {cf / bf:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
