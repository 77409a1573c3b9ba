# pd gains tuned by dualarm-tune pd --trials 200 (dualarm 0.2.0, 2026-12-15).
# Objective: the worst-case total ISE over the training runs, under two constraints: no run
# loses the object, worst-case chattering <= 3000 N m/s (dualarm.tune). Sampler: Optuna TPE
# (multivariate, seed 0), the same for every controller, the same number of trials.
# Training: 12 runs, circle,model_error, circle,payload_step, circle,payload_step+model_error, square,model_error, square,payload_step, square,payload_step+model_error,
#   encoder noise, seeds [0, 1].
#   tuned:   worst ISE 0.0001132 rad^2 s, worst chattering 2933 N m/s, lost 0/12
#   default: worst ISE 0.0003055 rad^2 s, worst chattering 7683 N m/s, lost 4/12
# Held out: 12 runs, circle,force_pulse, square,force_pulse+model_error, circle,light+payload_step, square,light, circle,nominal, square,payload_step,
#   encoder noise, seeds [100, 101].
#   tuned:   worst ISE 9.672e-05 rad^2 s, worst chattering 2965 N m/s, lost 4/12
#   default: worst ISE 0.0002324 rad^2 s, worst chattering 7709 N m/s, lost 6/12
# Trial 109: m3=0.177315, omega=82.7985, zeta=0.300047
defaults:
  - /schema/controller/pd@_here_
  - _self_
name: pd_tuned
kp: [1371.12, 1371.12, 1215.6]
kd: [9.93739, 9.93739, 8.81025]
