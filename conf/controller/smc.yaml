# The paper's sliding-mode controller: switching term K sign(s) (gains from dualarm.config.ControllerConfig).
name: smc
