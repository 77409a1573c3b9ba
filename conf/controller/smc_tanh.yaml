# SMC with a smooth switching term: K tanh(s / eps).
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc_tanh
switching: tanh
