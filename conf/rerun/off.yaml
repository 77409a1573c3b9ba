# No live stream to the Rerun viewer (schema: dualarm.sinks.RerunConfig).
mode: "off"
