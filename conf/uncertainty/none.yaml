# The controller's model is exact.
name: none
