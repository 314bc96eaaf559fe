"""Learned (amortised) planners for the categorical planning levels.

- :mod:`aihgm.planners.abstract_task`: the planning level's own generative model as a fast, batched simulator
  (the "faster abstraction of the lower levels" the planner is trained in);
- :mod:`aihgm.planners.dqn`: the seed paper's Double DQN planner, trained there, and
  :class:`~aihgm.planners.dqn.DQNPolicy`, its greedy action or softmax policy prior for the level;
- :mod:`aihgm.planners.train_cli`: ``aihgm train planner --task box-door``.
"""
