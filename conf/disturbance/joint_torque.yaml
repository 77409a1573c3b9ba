# A 0.5 N m torque on every joint from 2.0 s to the end, added to the applied torque: a
# disturbance in the input channel (matched), half the SMC's switching gain
# (torque, start and duration: dualarm.disturbances.builtin.JointTorque).
defaults:
  - /schema/disturbance/joint_torque@_here_
  - _self_
name: joint_torque
