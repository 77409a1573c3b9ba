# The default object held by high-friction pads, mu = 3.0 (soft silicone or textured rubber
# pads, whose dry friction coefficient on a clean rigid surface is 2-4): three times the 0.98
# that holding 1 kg with 5 N per side needs at rest, above the largest mu_req that the paper's
# runs reach (about 2 at the square's corners), so the nominal runs never slide (MODEL §3).
name: high_friction
mu: 3.0  # [-]
