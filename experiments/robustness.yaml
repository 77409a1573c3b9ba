description: |
  Robustness: payload mass (light 0.5, nominal 1, heavy 2 kg) x model uncertainty (none, and a 20 %
  under-estimate of link masses and payload with unmodelled joint friction) x controller (SMC, PD)
  on the nominal circle; 12 runs. The gains stay those tuned on the nominal circle.
sweeps:
  grid: payload=light,nominal,heavy uncertainty=none,model_error controller=smc,pd
