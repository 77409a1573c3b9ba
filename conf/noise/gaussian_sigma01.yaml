# The paper's Table 2 heading: sigma = 0.1 rad.
name: gaussian_sigma01
sigma: 0.1  # [rad]
velocity: filtered_difference
