# object_impedance_hybrid gains tuned by dualarm-tune object_impedance_hybrid --trials 200 (dualarm 0.2.0, 2026-12-20).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.studies.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 3.63e-07 rad^2 s, worst chattering 2965 N m/s, lost 0/12
#   default: worst ISE 2.045e-05 rad^2 s, worst chattering 1754 N m/s, lost 0/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 3.667e-07 rad^2 s, worst chattering 3070 N m/s, lost 0/12
#   default: worst ISE 2.047e-05 rad^2 s, worst chattering 1824 N m/s, lost 0/12
# Trial 179: force_omega=11.5905, omega=183.72, zeta=0.301879
defaults:
  - /schema/controller/object_impedance@_here_
  - _self_
name: object_impedance_hybrid_tuned
tangential: position
damping: [110.922, 110.922, 110.922]
stiffness: [33752.9, 33752.9, 33752.9]
force_omega: 11.5905
