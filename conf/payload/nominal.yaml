# The paper's 1 kg object (dualarm.config.PayloadConfig).
name: nominal
