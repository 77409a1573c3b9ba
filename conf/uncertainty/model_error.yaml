# The controller underestimates link masses and payload by 20 %; the plant has unmodelled viscous friction.
name: model_error
link_mass_scale: 0.8
payload_scale: 0.8
friction: [0.05, 0.05, 0.05]  # [N m s/rad]
