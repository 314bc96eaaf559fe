"""The stateful side: the MuJoCo simulator loop and offscreen video. Inference never imports from here."""

from aihgm.sim.simulator import Proprioception, Simulator

__all__ = ["Simulator", "Proprioception"]
