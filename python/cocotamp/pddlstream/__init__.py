"""PDDLStream's API over cocotamp's stream planner (see `algorithms.meta.solve`)."""
