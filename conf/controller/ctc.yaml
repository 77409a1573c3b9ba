# Computed-torque control: feedback linearisation on the nominal model, PD outer loop
# (Kp = omega^2, Kd = 2 zeta omega). Gains: dualarm.controllers.ctc.CTCConfig.
defaults:
  - /schema/controller/ctc@_here_
  - _self_
name: ctc
