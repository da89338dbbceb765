"""The study: its configuration, the pipeline (reproduce, optimise, synthesise, cross-check)
and the report."""
