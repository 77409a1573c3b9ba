description: |
  Monte Carlo (issue 6): SMC against PD on the circle over 100 seeds, under encoder noise
  (sigma = 1e-4 rad, filtered-difference velocity) alone and with the 1 N payload step at 2.3 s.
  sim.seed seeds the sensor noise, so SMC and PD of one seed see the same noise (common random
  numbers). Both sweeps carry the noise: without it a run does not depend on its seed, and 100
  seeds of the noise-free payload step would be 100 copies of one run.
  Batched (one process per block of seeds, one Parquet dataset; the way to run it):
    dualarm-study monte_carlo --batched [--n-seeds 100] [--jobs 2] [--out results]
  or, without the report, python -m dualarm.batch monte_carlo [--n-seeds 100] [--workers 2]
  As separate Hydra jobs (400 process-level jobs; slow, same configurations):
    dualarm-study monte_carlo --jobs 2
# Each sweep is one Hydra multirun (the cartesian product of its overrides): 2 x 100 runs each.
# The batched path (dualarm.batch.load_study) reads the same lines; it sweeps only controller and
# sim.seed, and every sweep must use the same seeds.
sweeps:
  noise: path=circle controller=smc,pd noise=encoder sim.seed=range(0,100) rerun=off
  payload_step: path=circle controller=smc,pd noise=encoder disturbance=payload_step sim.seed=range(0,100) rerun=off
# Options of the batched path only.
batch:
  block_size: 25  # seeds per block: one Parquet file per (controller, scenario, block of seeds)
  traces: false   # metrics always; per-run time series on request (about 5 MB per 5 s run)
