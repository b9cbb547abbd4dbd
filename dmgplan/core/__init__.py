"""Plumbing every layer may use: deterministic JSON and atomic writes, schema tags, the cache folder, the version.

This is the bottom package above :mod:`dmgplan.errors`: it imports nothing else from dmgplan, so any
module (geometry to viz) can read and write JSON, name a document's schema or find the cache folder
without depending on the packages that write documents (:mod:`dmgplan.io`).
"""
