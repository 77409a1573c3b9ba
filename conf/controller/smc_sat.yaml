# SMC with a boundary layer: K sat(s / eps).
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc_sat
switching: sat
