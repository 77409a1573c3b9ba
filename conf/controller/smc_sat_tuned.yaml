# smc_sat gains tuned by dualarm-tune smc_sat --trials 200 (dualarm 0.2.0, 2026-12-15).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 4.769e-06 rad^2 s, worst chattering 2967 N m/s, lost 0/12
#   default: worst ISE 7.189e-06 rad^2 s, worst chattering 4247 N m/s, lost 0/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 4.784e-06 rad^2 s, worst chattering 3060 N m/s, lost 0/12
#   default: worst ISE 7.237e-06 rad^2 s, worst chattering 4356 N m/s, lost 0/12
# Trial 125: eps=0.202463, k=1.56342, lam=77.145
defaults:
  - /schema/controller/smc@_here_
  - _self_
name: smc_sat_tuned
switching: sat
lam: [77.145, 77.145, 77.145]
k: [1.56342, 1.56342, 1.56342]
eps: 0.202463
