description: |
  Chattering: the paper's SMC with sign(s), against the boundary-layer versions sat(s/eps) and
  tanh(s/eps) over a range of boundary-layer widths eps [rad/s], on the nominal circle; 11 runs.
  Compare the chattering metric (total variation of tau per second) with the tracking ISE.
sweeps:
  sign: controller=smc
  boundary_layer: controller=smc_sat,smc_tanh controller.eps=0.01,0.02,0.05,0.1,0.2
