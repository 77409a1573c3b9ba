# The paper's arms (Table 1), from dualarm.config.ArmConfig.
