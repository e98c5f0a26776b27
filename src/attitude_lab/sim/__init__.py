"""Simulation layer: the only part of attitude_lab (besides ``record``) that imports MuJoCo.

- :mod:`attitude_lab.sim.capture` — plain NumPy containers (:class:`ModelInfo`, :class:`Chunk`)
  describing a model's kinematic tree and chunks of captured state. It does not import MuJoCo,
  so checks and recordings can use it without a simulator.
- :mod:`attitude_lab.sim.models` — find and load bundled models or any MJCF file.
- :mod:`attitude_lab.sim.harness` — set the initial state, step MuJoCo, capture chunks.

This ``__init__`` imports nothing, so ``import attitude_lab.sim.capture`` stays MuJoCo-free.
"""
