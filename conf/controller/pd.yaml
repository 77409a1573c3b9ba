# PD with arm gravity compensation, the paper's baseline.
# Gains and their units: dualarm.controllers.pd.PDConfig (the schema below).
defaults:
  - /schema/controller/pd@_here_
  - _self_
name: pd
