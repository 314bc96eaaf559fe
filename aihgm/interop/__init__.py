"""Drop-in interfaces to other active-inference libraries, built on :mod:`aihgm.messages`.

- :mod:`aihgm.interop.pymdp` -- ``Agent`` with the constructor and methods of ``pymdp.agent.Agent`` (inferactively-pymdp
  1.x); it does not import pymdp.
"""
