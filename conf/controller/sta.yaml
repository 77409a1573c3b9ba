# Super-twisting sliding mode (Levant 1993): continuous control, no boundary layer.
# Gains: dualarm.controllers.sta.STAConfig.
defaults:
  - /schema/controller/sta@_here_
  - _self_
name: sta
