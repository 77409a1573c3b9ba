# The paper's text: noise variance 0.005 rad^2, i.e. sigma = sqrt(0.005) rad.
# At this level a physically held object is dropped within tens of milliseconds (MODEL §6).
name: gaussian_paper
sigma: 0.0707106781  # [rad] sqrt(0.005)
velocity: filtered_difference
