# SMC with a smooth switching term: K tanh(s / eps).
name: smc_tanh
switching: tanh
