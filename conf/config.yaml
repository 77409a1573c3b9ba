# dualarm: the primary config of the `dualarm` command (Hydra).
#
# Every numeric default lives once, in the dataclasses of src/dualarm/config.py;
# `dualarm_schema` (registered by src/dualarm/schema.py) types every key, so an
# unknown key or a wrong type fails when the config is composed, and an
# out-of-range value fails when it is converted to dualarm.Config.
# The options below only name themselves and state what they change.
defaults:
  - dualarm_schema
  - arm: default
  - object: default
  - payload: nominal
  - path: circle
  - controller: smc
  - disturbance: none
  - noise: none
  - uncertainty: none
  - sim: default
  - rerun: save
  - _self_

out_root: results  # every run writes <out_root>/<study>/<run name>/
study: runs        # the study folder; dualarm-study sets it to the study's name
force: false       # re-run runs that are already complete with the same config
timeseries: true   # write timeseries.parquet beside metrics.parquet

hydra:
  job:
    name: dualarm
    chdir: false
  # Hydra's own logs (.hydra/ and dualarm.log) go beside the results of the study.
  run:
    dir: ${out_root}/${study}/.hydra-logs/run_${now:%Y-%m-%d_%H-%M-%S-%f}
  sweep:
    dir: ${out_root}/${study}/.hydra-logs/multirun_${now:%Y-%m-%d_%H-%M-%S-%f}
    subdir: ${hydra.job.num}
  help:
    app_name: dualarm
    header: |-
      dualarm: two cooperating 3-DOF arms carrying an object, under SMC or PD control.

        dualarm path=square controller=pd                 one run
        dualarm -m path=circle,square controller=smc,pd   a sweep (add hydra/launcher=joblib for parallel jobs)
        dualarm payload.mass=2 sim.duration=8             override any value
        dualarm-study paper_table2 [--jobs 2]             a named study (experiments/)

      Results: <out_root>/<study>/<choices>/{timeseries,metrics}.parquet (default results/runs/).
    footer: |-
      Use --cfg job to print the resolved config, --hydra-help for Hydra's own options.
