description: |
  Sliding-mode theory checked on the paper's plant (docs/model.md §13): the steady sliding
  accuracy sup |s| (metric sacc, the run's second half) against the control period T_s and
  against the motor lag mu, with the log-log slope fitted and compared with the theory's order
  (sign SMC O(T_s), super-twisting O(T_s^2); with a first-order actuator O(mu) and O(mu^2)),
  and the implicit sign SMC against the explicit one and the boundary layer on ISE and
  chattering across T_s, and the boundary layer's band |s| <= eps, |e| <= eps / lam over 30 seeds of
  encoder noise, and the time to reach the surface from an initial offset against its bound.
  And the invariance of the sliding motion to a matched disturbance (a torque on the joints) against
  the error an unmatched one (a force on the object) leaves. Nominal circle, 2 s per run, metrics
  only but for reach, relay_joint, matched and unmatched; 298 runs.

    ts_*        T_s = 0.25, 0.5, 1, 2, 4 ms with the continuous-time gains unchanged and the
                integration step fixed at T_s / substeps = 0.125 ms; sign, implicit, sat, STA
    tsme_*      the same under uncertainty=model_error (the controller's masses 20 % low,
                unmodelled joint friction): a disturbance that does not vanish with T_s
    integrator  T_s = 1 ms with substeps 4, 16, 32 (step 0.25, 0.0625, 0.03125 ms; ts_1ms has 8):
                sup |s| must not depend on the step
    mu_*        the motor lag mu = 0.25 .. 8 ms (a factor 32) at T_s = 0.1 ms, one substep; sign, STA
    layer       smc_sat at eps = 0.01 .. 0.2 rad/s under encoder noise, 30 seeds each (the ISE against
                chattering trade-off, and the worst violation of the layer's band)
    reach       from sim.initial_offset = (0.02, -0.01, 0.01) rad, exact model and model error; sign,
                sat, STA, with time series (0.5 s)
    sampling_floor  smc_sat at eps = 0.01, 0.02 with the ideal sensor: the layer's band without noise
    noise_floor smc_sat at eps = 0.01 under encoder noise at T_s = 0.25 ms, 30 seeds: the noise without
                the sampling floor (the layer's gain T_s g K / eps four times lower)
    relay_joint the sign law through the motor lag mu = 1, 2, 4, 8 ms at T_s = 0.1 ms, with time series
                (0.4 s): joint 1 of each arm (decoupled in M) against harmonic balance
    matched     a torque d = 0, 0.25, 0.5, 0.75 and 1.5 N m on every joint (disturbance=joint_torque, the
                input channel) from 0.1 s; sign, implicit, sat, STA and PD; 1.2 s with time series (the
                means over the second half)
    unmatched   a downward force F = 0, 1, 2, 3 N on the object (disturbance=force_pulse held to the end)
                from 0.1 s; the same laws, 1.2 s with time series
sweeps:
  ts_0.25ms: controller=smc,smc_implicit,smc_sat,sta sim.dt=0.00025 sim.substeps=2 sim.duration=2 timeseries=false rerun=off
  ts_0.5ms: controller=smc,smc_implicit,smc_sat,sta sim.dt=0.0005 sim.substeps=4 sim.duration=2 timeseries=false rerun=off
  ts_1ms: controller=smc,smc_implicit,smc_sat,sta sim.dt=0.001 sim.substeps=8 sim.duration=2 timeseries=false rerun=off
  ts_2ms: controller=smc,smc_implicit,smc_sat,sta sim.dt=0.002 sim.substeps=16 sim.duration=2 timeseries=false rerun=off
  ts_4ms: controller=smc,smc_implicit,smc_sat,sta sim.dt=0.004 sim.substeps=32 sim.duration=2 timeseries=false rerun=off
  tsme_0.25ms: controller=smc,smc_implicit,smc_sat,sta uncertainty=model_error sim.dt=0.00025 sim.substeps=2 sim.duration=2 timeseries=false rerun=off
  tsme_0.5ms: controller=smc,smc_implicit,smc_sat,sta uncertainty=model_error sim.dt=0.0005 sim.substeps=4 sim.duration=2 timeseries=false rerun=off
  tsme_1ms: controller=smc,smc_implicit,smc_sat,sta uncertainty=model_error sim.dt=0.001 sim.substeps=8 sim.duration=2 timeseries=false rerun=off
  tsme_2ms: controller=smc,smc_implicit,smc_sat,sta uncertainty=model_error sim.dt=0.002 sim.substeps=16 sim.duration=2 timeseries=false rerun=off
  tsme_4ms: controller=smc,smc_implicit,smc_sat,sta uncertainty=model_error sim.dt=0.004 sim.substeps=32 sim.duration=2 timeseries=false rerun=off
  integrator: controller=smc,smc_implicit,sta sim.dt=0.001 sim.substeps=4,16,32 sim.duration=2 timeseries=false rerun=off
  mu_0.25ms: controller=smc,sta actuator=motor actuator.time_constant=[2.5e-4,2.5e-4,2.5e-4] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  mu_0.5ms: controller=smc,sta actuator=motor actuator.time_constant=[5.0e-4,5.0e-4,5.0e-4] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  mu_1ms: controller=smc,sta actuator=motor actuator.time_constant=[1.0e-3,1.0e-3,1.0e-3] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  mu_2ms: controller=smc,sta actuator=motor actuator.time_constant=[2.0e-3,2.0e-3,2.0e-3] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  mu_4ms: controller=smc,sta actuator=motor actuator.time_constant=[4.0e-3,4.0e-3,4.0e-3] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  mu_8ms: controller=smc,sta actuator=motor actuator.time_constant=[8.0e-3,8.0e-3,8.0e-3] sim.dt=0.0001 sim.substeps=1 sim.duration=2 timeseries=false rerun=off
  layer: controller=smc_sat controller.eps=0.01,0.02,0.05,0.1,0.2 sensor=encoder sim.seed=range(0,30) sim.duration=2 timeseries=false rerun=off
  reach: controller=smc,smc_sat,sta uncertainty=none,model_error sim.initial_offset=[0.02,-0.01,0.01] sim.duration=0.5 rerun=off
  matched: controller=smc,smc_implicit,smc_sat,sta,pd disturbance=joint_torque disturbance.joint_torque_start=0.1 disturbance.joint_torque=[0,0,0,0,0,0],[0.25,0.25,0.25,0.25,0.25,0.25],[0.5,0.5,0.5,0.5,0.5,0.5],[0.75,0.75,0.75,0.75,0.75,0.75],[1.5,1.5,1.5,1.5,1.5,1.5] sim.duration=1.2 rerun=off
  unmatched: controller=smc,smc_implicit,smc_sat,sta,pd disturbance=force_pulse disturbance.pulse_start=0.1 disturbance.pulse_duration=10 disturbance.pulse_force=[0,0,0],[0,0,-1],[0,0,-2],[0,0,-3] sim.duration=1.2 rerun=off
  sampling_floor: controller=smc_sat controller.eps=0.01,0.02 sim.duration=2 timeseries=false rerun=off
  noise_floor: controller=smc_sat controller.eps=0.01 sensor=encoder sim.dt=0.00025 sim.substeps=2 sim.seed=range(0,30) sim.duration=2 timeseries=false rerun=off
  relay_joint: controller=smc actuator=motor actuator.time_constant=[1.0e-3,1.0e-3,1.0e-3],[2.0e-3,2.0e-3,2.0e-3],[4.0e-3,4.0e-3,4.0e-3],[8.0e-3,8.0e-3,8.0e-3] sim.dt=0.0001 sim.substeps=1 sim.duration=0.4 rerun=off
