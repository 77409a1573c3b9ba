description: |
  Robustness margins of the object-level controllers against the joint-space ones: for each, the
  encoder noise sigma, the payload step weight, the downward force-pulse amplitude, the actuator's
  transport delay and its motor time constant at which the object is lost in at least 5 % of the
  runs (95 % bootstrap interval), on the adaptive grid of robustness_margins, on the circle
  (common random numbers). With a fixed 5 N squeeze at mu = 1.5 no controller holds a payload step
  above the grasp's friction limit 2 mu F_n - m g = 5.2 N; the load-adaptive squeeze
  (object_impedance_adaptive, up to 15 N) raises it. Metrics only.
margins:
  controllers: [object_impedance, object_impedance_adaptive, object_smc, object_impedance_hybrid_tuned, ctc, sta]
  base: path=circle timeseries=false rerun=off
  level: 0.05
  points: 9          # coarse grid values per parameter
  seeds: 16          # seeds per coarse value
  refine_points: 6   # values in the bracket where P(drop) crosses the level (ends included)
  refine_seeds: 48   # seeds per refined value
  parameters:
    noise_sigma:
      set: sensor.sigma={v}
      read: sensor.sigma
      overrides: sensor=encoder
      scale: log
      range: [1.0e-5, 1.0e-1]
      unit: rad
      label: encoder noise σ
    payload_step_weight:
      set: disturbance.payload_step_weight={v}
      read: disturbance.payload_step_weight
      overrides: disturbance=payload_step sensor=encoder
      range: [0.2, 16.2]
      unit: N
      label: payload step weight
    pulse_amplitude:
      set: disturbance.pulse_force=[0.0,0.0,-{v}]
      read: disturbance.pulse_force[2]
      sign: -1
      overrides: disturbance=force_pulse sensor=encoder
      range: [0.5, 16.5]
      unit: N
      label: downward force-pulse amplitude (0.1 s)
    delay:
      set: actuator.delay={v}
      read: actuator.delay
      overrides: actuator=motor sensor=encoder
      integer: true
      range: [0, 16]
      unit: control periods (1 ms)
      label: transport delay
    motor_time_constant:
      set: actuator.time_constant=[{v},{v},{v}]
      read: actuator.time_constant[0]
      overrides: actuator=motor sensor=encoder
      scale: log
      range: [1.0e-4, 1.0e-1]
      unit: s
      label: motor time constant T_m
