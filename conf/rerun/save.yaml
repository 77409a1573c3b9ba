# Save the run's Rerun recording as <run folder>/recording.rrd, written as the run goes
# (schema: dualarm.sinks.RerunConfig; entity paths in dualarm.sinks.rerun).
# Open it with `rerun <run folder>/recording.rrd`; several at once compare runs.
mode: save
