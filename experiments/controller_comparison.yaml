description: |
  Controllers compared fairly: SMC (sign, implicit and sat), PD, computed torque and super-twisting, each with
  its default gains and with the gains dualarm-tune found on the same budget (controller=<preset>_tuned),
  on the paper's scenarios and on the held-out ones of the tuning (dualarm.tune.HELD_OUT: scenarios
  and seeds the tuning never saw), under encoder noise, 30 seeds each (common random numbers);
  with them the object-level laws (object_impedance, its preset and its load-adaptive squeeze,
  object_smc and its preset, object_impedance_hybrid and its preset; MODEL §14); 3,420 runs,
  metrics only. The report pairs the controllers seed by seed (Wilcoxon, Holm).

  The tuned presets are conf/controller/*_tuned.yaml; rerun the tuning with
  dualarm-tune PRESET --trials 200 --write-preset.
# Each block is one sweep: 19 controllers x 30 seeds.
sweeps:
  circle: path=circle controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  square: path=square controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  circle_payload_step: path=circle disturbance=payload_step controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(0,30) timeseries=false rerun=off
  held_out_circle_force_pulse: path=circle disturbance=force_pulse controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(100,130) timeseries=false rerun=off
  held_out_square_pulse_model_error: path=square disturbance=force_pulse uncertainty=model_error controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(100,130) timeseries=false rerun=off
  held_out_circle_light_step: path=circle payload=light disturbance=payload_step controller=smc,smc_implicit,smc_sat,pd,ctc,sta,smc_tuned,smc_implicit_tuned,smc_sat_tuned,pd_tuned,ctc_tuned,sta_tuned,object_impedance,object_impedance_tuned,object_impedance_adaptive,object_smc,object_smc_tuned,object_impedance_hybrid,object_impedance_hybrid_tuned sensor=encoder sim.seed=range(100,130) timeseries=false rerun=off
# Default PD loses the object in some of these runs (a friction-limited grasp): that is a result.
expect_failure: [circle, square, circle_payload_step, held_out_circle_force_pulse, held_out_square_pulse_model_error, held_out_circle_light_step]
