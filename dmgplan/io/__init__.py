"""Documents in and out: deterministic JSON, schema names, reading plans back, validation, robot-frame export."""
