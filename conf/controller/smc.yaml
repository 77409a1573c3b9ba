# The paper's sliding-mode controller: switching term K sign(s).
# Gains and their units: dualarm.controllers.smc.SMCConfig (the schema below).
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc
