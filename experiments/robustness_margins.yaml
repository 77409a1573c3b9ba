description: |
  Robustness margins: for each controller, the encoder noise sigma, the payload step weight, the
  downward force-pulse amplitude, the actuator's transport delay and its motor time constant at which
  the object is lost (it slips out of the friction-limited grasp, a contact opens or the end-effectors
  cross) in at least 5 % of the runs, with a 95 % bootstrap interval; on an adaptive grid (a coarse
  grid, then a refinement where P(drop) crosses 5 %, and a second where the first found the crossing
  at its end), 19,440 runs planned on the circle (those the grids share run once; a second refinement
  comes on top). Metrics only. The object-level laws are here on the joint-space laws' grids: the
  load-adaptive squeeze holds past the payload step's and the pulse's 8 N ends (censored, > 8.2 N
  and > 8.5 N); object_level_margins searches them on wider ranges.

  The payload step, the force pulse, the delay and the motor lag run under encoder noise
  (sigma = 1e-4 rad) so that their seeds draw different noise; the noise parameter sweeps sigma
  itself. The delay and the lag are each the only stage of the actuator (actuator=motor), so that
  each margin is its own. Seeds are shared between controllers (common random numbers). See
  dualarm.margins for the estimate.
margins:
  controllers: [smc, smc_sat, sta, ctc, pd, object_impedance, object_impedance_adaptive, object_impedance_hybrid, object_impedance_hybrid_tuned]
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
      range: [0.2, 8.2]
      unit: N
      label: payload step weight
    pulse_amplitude:
      set: disturbance.pulse_force=[0.0,0.0,-{v}]
      read: disturbance.pulse_force[2]
      sign: -1
      overrides: disturbance=force_pulse sensor=encoder
      range: [0.5, 8.5]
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
