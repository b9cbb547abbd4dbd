"""Documents in and out: reading plans, gaits and DMGs back, validation, robot-frame export.

The JSON encoding, the schema names and the cache folder they use are plumbing in :mod:`dmgplan.core`.
"""
