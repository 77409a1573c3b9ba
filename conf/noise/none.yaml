# The ideal sensor: true joint angles and rates.
name: none
