# The default object held by a low-friction contact, mu = 1.0 (hard rubber or plastic on a
# smooth object): just above the 0.98 that holding 1 kg with 5 N per side needs at rest, so
# every acceleration of the object makes the grasp slide (MODEL §3; the paper's marginal grip).
name: low_friction
mu: 1.0  # [-]
