# PD with arm gravity compensation (kp, kd from dualarm.config.ControllerConfig).
name: pd
kind: pd
