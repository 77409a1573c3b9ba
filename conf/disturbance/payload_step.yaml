# The paper's "mass disturbance 1 N": the object gets 1 N heavier at payload_step_time (2.3 s).
name: payload_step
payload_step_weight: 1.0  # [N]
