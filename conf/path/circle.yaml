# The nominal path: a horizontal circle (radius, centre and lap time from dualarm.config.PathConfig).
name: circle
