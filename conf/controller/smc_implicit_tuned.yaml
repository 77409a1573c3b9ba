# smc_implicit gains tuned by dualarm-tune smc_implicit --trials 200 (dualarm 0.2.0, 2026-12-20).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.studies.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 0.000102 rad^2 s, worst chattering 2995 N m/s, lost 0/12
#   default: worst ISE 4.957e-06 rad^2 s, worst chattering 5533 N m/s, lost 0/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 0.0001048 rad^2 s, worst chattering 3019 N m/s, lost 0/12
#   default: worst ISE 5.187e-06 rad^2 s, worst chattering 5578 N m/s, lost 0/12
# Trial 193: eps=0.0356765, k=0.45689, lam=28.2187
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc_implicit_tuned
switching: implicit
lam: [28.2187, 28.2187, 28.2187]
k: [0.45689, 0.45689, 0.45689]
eps: 0.0356765
