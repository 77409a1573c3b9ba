description: |
  Object-level cooperative control against joint-space control: object_impedance (fixed 5 N
  squeeze, its dualarm-tune preset, and the load-adaptive squeeze), object_smc and its preset,
  object_impedance_hybrid (the relative position held across the normal) and its preset, and the
  joint-space smc, pd, ctc and ctc_tuned, on the circle and the square, with the paper's payload step, the 20 % model error,
  and payload steps of 6 and 10 N (above what a fixed 5 N squeeze holds at mu = 1.5, about 5.2 N);
  all under encoder noise, seeds 0-29 (common random numbers); 1,982 runs, metrics only but for
  two that write their time series for the report's figure of the squeeze rising with the load:
  the adaptive and the fixed squeeze under the 10 N step, seed 100 (a run of seed 0 is already
  one of circle_step_10N's, which writes metrics only).
  The internal force is the mean squeeze (f1_n + f2_n) / 2: squeeze_rms_N is its error against
  5 N (for the adaptive squeeze, also its rise with the load).
sweeps:
  circle: path=circle controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  square: path=square controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  circle_payload_step: path=circle disturbance=payload_step controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  circle_model_error: path=circle uncertainty=model_error controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  circle_step_6N: path=circle disturbance=payload_step disturbance.payload_step_weight=6 controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  circle_step_10N: path=circle disturbance=payload_step disturbance.payload_step_weight=10 controller=object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned,smc,pd,ctc,ctc_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  squeeze_with_load: path=circle disturbance=payload_step disturbance.payload_step_weight=10 controller=object_impedance_adaptive,object_impedance sensor=encoder sim.seed=100 timeseries=true rerun=off
# The friction-limited grasp drops the object in some runs (default PD; every fixed squeeze under
# a 6 or 10 N step): that is a result.
expect_failure: [circle, square, circle_payload_step, circle_model_error, circle_step_6N, circle_step_10N, squeeze_with_load]
