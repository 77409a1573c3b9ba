# sta gains tuned by dualarm-tune sta --trials 200 (dualarm 0.2.0, 2026-12-15).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 2.585e-07 rad^2 s, worst chattering 2986 N m/s, lost 0/12
#   default: worst ISE 1.351e-06 rad^2 s, worst chattering 1598 N m/s, lost 0/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 2.564e-07 rad^2 s, worst chattering 3074 N m/s, lost 0/12
#   default: worst ISE 1.371e-06 rad^2 s, worst chattering 1640 N m/s, lost 0/12
# Trial 150: k1=9.77879, k2=229.197, lam=149.202
defaults:
  - /schema/controller/sta@_here_
  - _self_
name: sta_tuned
lam: [149.202, 149.202, 149.202]
k1: [9.77879, 9.77879, 9.77879]
k2: [229.197, 229.197, 229.197]
