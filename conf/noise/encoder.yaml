# A realistic joint encoder; velocities from a filtered difference of the measured angles.
name: encoder
sigma: 1.0e-4  # [rad]
velocity: filtered_difference
