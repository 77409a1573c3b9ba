# smc gains tuned by dualarm-tune smc --trials 200 (dualarm 0.2.0, 2026-12-15).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 0.0003126 rad^2 s, worst chattering 2956 N m/s, lost 0/12
#   default: worst ISE 5.319e-06 rad^2 s, worst chattering 5914 N m/s, lost 0/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 0.0003177 rad^2 s, worst chattering 2967 N m/s, lost 0/12
#   default: worst ISE 5.505e-06 rad^2 s, worst chattering 5957 N m/s, lost 0/12
# Trial 65: eps=0.00838549, k=0.453853, lam=18.6385
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc_tuned
lam: [18.6385, 18.6385, 18.6385]
k: [0.453853, 0.453853, 0.453853]
eps: 0.00838549
