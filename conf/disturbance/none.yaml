# No disturbance.
name: none
