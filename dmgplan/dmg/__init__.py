"""The Dexterous Manipulation Graph: the graph, its build, FCL collision checks, obstacles, cache, summary and import."""
