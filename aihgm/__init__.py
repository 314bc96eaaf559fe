"""aihgm: explicit hierarchical generative models that drive robots.

Folders follow the structure of the seed paper (Yuan et al., "Hierarchical generative modelling for autonomous
robots"):

- ``model``      -- declaring a factorised, multi-rate hierarchical generative model; its joint density; sampling.
- ``messages``   -- inverting it by message passing (belief updates, free energy, prediction errors).
- ``components`` -- robotics components that live in a level's policy prior (impedance, minimum-jerk MPC, IK, ...).
- ``levels``     -- the paper's three levels for Valkyrie: ``joint`` (500 Hz), ``stability`` (25 Hz), ``planning`` (0.5 Hz).
- ``lesions``    -- pure functions model -> model that cut, scale or replace named parts.
- ``body``       -- the Valkyrie robot: parameter table, MJCF generator, Pinocchio model.
- ``worlds``     -- the task worlds and their perturbations, built with ``mujoco.MjSpec``.
- ``sim``        -- the stateful simulator loop (NumPy/MuJoCo), the one place where inference meets physics.
- ``tasks``      -- runnable tasks (``aihgm run TASK``).
"""

__version__ = "0.1.0"
