"""The simulation layer: open-loop runs of a model in a wind.

:mod:`.simulate` (the one :class:`~mpc_parafoil.simulation.simulate.Simulator`) with its control
schedules (:mod:`.schedule`), release states (:mod:`.release`), health checks (:mod:`.health`),
batches (:mod:`.batch`) and the :class:`~mpc_parafoil.simulation.trajectory.Trajectory` it returns
(:mod:`.trajectory`). It imports the model, analysis and world layers.
"""
