description: |
  The grid of the paper's Table 2 (MODEL §6): the circle and the square, each with SMC (sign, the
  paper's) and PD, nominal; then SMC and PD on the circle under the 1 N payload step, under
  encoder noise (sigma = 1e-4 rad) and under the paper's own noise (sigma^2 = 0.005 rad^2).
  The last two runs are expected to end with dropped objects, reported as failed runs.
# Each block is one sweep (the cartesian product of its overrides); 10 runs in all.
sweeps:
  nominal: path=circle,square controller=smc,pd
  payload_step: path=circle controller=smc,pd disturbance=payload_step
  encoder_noise: path=circle controller=smc,pd noise=encoder
  paper_noise: path=circle controller=smc,pd noise=gaussian_paper
# The paper's noise drops the object under both controllers: those failures are the result.
expect_failure: [paper_noise]
