# SMC with a boundary layer: K sat(s / eps).
name: smc_sat
switching: sat
