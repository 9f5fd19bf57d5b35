"""The study core: every design study (sweeps, Sobol' sensitivity, optimisation) and its metrics.

It sits above the physics, control, analysis and flight modules and below ``config/``,
``report/`` and the CLI: nothing here reads files or draws figures.
"""
