# A compliant object, k_e = 500 N/m: squeezed 10 mm at 5 N (dualarm.config.ObjectConfig, MODEL §3).
name: default
