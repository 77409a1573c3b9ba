# A 5 N downward push on the object for pulse_duration (0.1 s) from pulse_start (2.0 s).
name: force_pulse
pulse_force: [0.0, 0.0, -5.0]  # [N] world frame
