# A horizontal square with rounded corners (side and corner radius from dualarm.config.PathConfig).
name: square
kind: square
