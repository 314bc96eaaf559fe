"""Valkyrie as one explicit hierarchical generative model, and the one runner that inverts it against the simulator.

- :mod:`~aihgm.robot.model` -- the three levels (joint 500 Hz, stability 25 Hz, planning 0.5 Hz), declared with
  :mod:`aihgm.model`;
- :mod:`~aihgm.robot.joint`, :mod:`~aihgm.robot.stability`, :mod:`~aihgm.robot.planning` -- each level's belief
  update and policy on the host, the fast forms of the model's message passing (tested against :mod:`aihgm.messages`);
- :mod:`~aihgm.robot.runner` -- the scheduler over the simulator; a task is a configuration of it;
- :mod:`~aihgm.robot.records` -- the read-outs per level and tick; :mod:`~aihgm.robot.lesions` -- lesions by name;
  :mod:`~aihgm.robot.describe` -- the model's summary for ``aihgm model show valkyrie-hierarchy``.
"""
