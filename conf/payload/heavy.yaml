name: heavy
mass: 2.0  # [kg]
