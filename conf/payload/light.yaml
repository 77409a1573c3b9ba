name: light
mass: 0.5  # [kg]
