r"""The one runner: the robot's hierarchical model, inverted level by level on its clocks, drives the simulator.

Every robot task is a configuration (:class:`Task`): a world, the stability level's policy components, a success
test. :func:`run` builds the model (:func:`aihgm.robot.model.valkyrie_hierarchy`), applies the lesions to it, and
ticks each level on its clock. Per 2 ms physics step:

1. the simulator is sensed (the encoders and velocities every step; the pelvis IMU's accelerometer every step; the
   whole proprioception, with IMUs and foot F/T, at a stability tick);
2. **joint level** (500 Hz): its Kalman belief (:class:`~aihgm.robot.joint.JointBelief`);
3. at a tick of the **stability level** (25 Hz): the ascending joint-state message arrives (the joint posterior, times
   the link's gain, plus its noise, after its delay), its belief is updated
   (:class:`~aihgm.robot.stability.StabilityBelief`); at a tick of the **planning level** (0.5 Hz), then, its
   categorical belief over the task (the command seen exactly, or the task's observations carried up from the
   stability level's belief) and its sub-goal; then the stability level's policy components act: the arms'
   component, then the legs' (:class:`Task`), on the base state its leg odometry senses, whose command descends to
   the joint level (after the link's delay);
4. the joint level's policy (:class:`~aihgm.robot.joint.ReflexArc`), the impedance reflex about the descending set
   point (a first-order hold over the stability period, :math:`q_d(t) = q_{set} - \dot q_{set} (T - t)`) through the
   joint level's inverse model of its drives, gives the torques the simulator's drives apply.

Perception runs bottom-up and action top-down within a step, so each level acts on a belief that has seen this
step's sensations. The simulator is the stateful side; the levels' updates are the tested fast forms of the model's
message passing. Read-outs (free energy, its complexity and accuracy, prediction errors per modality) are recorded
per tick of each level (:mod:`aihgm.robot.records`).
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

from aihgm.components.locomotion.leg_ik import RobotKinematics
from aihgm.lesions.lesions import Lesion, apply
from aihgm.robot import records
from aihgm.robot.joint import JointBelief, ReflexArc, reflex_parameters
from aihgm.robot.model import (
    ARM_JOINT_NAMES, JOINT, PLANNING, PLANNING_PERIOD, STABILITY, STABILITY_PERIOD, valkyrie_hierarchy,
)
from aihgm.robot.planning import PlanningBelief
from aihgm.robot.stability import StabilityBelief
from aihgm.sim.simulator import Simulator
from aihgm.tasks.episode import Episode
from aihgm.worlds import build_world
from aihgm.worlds.mechanisms import PelvisPush


@dataclasses.dataclass
class Command:
    """The stability level's descending message to the joint level, held for its period."""

    q: np.ndarray  # set points at the end of the period
    dq: np.ndarray  # their rate over the period (the first-order hold)
    tau: np.ndarray  # feedforward torque
    kd: np.ndarray  # damping: the velocity's precision
    zmp: np.ndarray  # the ZMP the legs' policy plans (its efference copy, for the stability level's transition)
    period: float


class Task:
    """A robot task as a configuration of the one runner. Subclasses set ``name``, ``command``, ``world``,
    ``default_duration`` and implement :meth:`legs` (and optionally :meth:`arms`, :meth:`after_step`,
    :meth:`finish`)."""

    name = "task"
    command = "stand"
    world = "flat"
    default_duration = 10.0

    def start_pose(self, seed: int) -> dict[str, float] | None:
        return None

    def start_place(self, world) -> tuple[float, float, float] | None:
        """Where in ``world`` the robot starts (pelvis x, y, heading), None: the world's own start."""
        return None

    def planning_level(self):
        """The task's own planning level (None: the level that holds ``command``)."""
        return None

    def planning(self, model, seed: int):
        """The planning level's belief and policy on the host: ``update()`` each 2 s returns its read-outs."""
        return PlanningBelief(model)

    def duration(self, world) -> float:
        """Simulated seconds when the command line gives none."""
        return self.default_duration

    def payload_kg(self, sim: Simulator) -> float:
        """The carried load the robot's model knows of (the task picked it up)."""
        return 0.0

    def push_window(self, world, duration: float) -> tuple[float, float]:
        """The span (s) a push declared ``at=random`` is drawn from: after the first 0.5 s, ending 1.5 s before the
        run does (a task may narrow it to its own activity, e.g. the walk)."""
        return 0.5, max(0.5, duration - 1.5)

    def setup(self, sim: Simulator, kinematics: RobotKinematics, estimator) -> None:
        """Build the stateful policy components for ``sim``."""

    def expected_contact(self) -> dict | None:
        return None

    def perceive(self, prop, st, time: float) -> None:
        """The stability level's belief of this tick (before the planning level, which may read it, and the arms)."""

    def arms(self, prop, st, time: float) -> np.ndarray | None:
        """The ``arms`` action: arm joint set points (``ARM_JOINT_NAMES`` order), or None to hold the legs' choice."""
        return None

    def legs(self, prop, st, first, arms, time: float) -> Command:
        raise NotImplementedError

    def after_step(self, sim: Simulator) -> bool:
        """Book-keeping after each physics step; False ends the run early."""
        return True

    def finish(self, sim: Simulator, episode: Episode) -> tuple[bool, dict]:
        """(success, the task's own summary fields); plots go to ``episode.out``."""
        return True, {}


class MessageLine:
    """A link's message on the host: ``gain`` times the value plus the link's noise (:meth:`transmit`), arriving
    ``delay`` seconds after it was sent (a line of that many fast ticks: :meth:`send`, :meth:`receive`)."""

    def __init__(self, link, dt: float, seed: int):
        self.gain, self.noise = float(link.gain), float(link.noise)
        self.steps = int(round(float(link.delay) / dt))
        self.rng = np.random.default_rng([int(link.noise_seed), seed])
        self.line: deque = deque()
        self.held, self.arrived = None, None  # the newest message that has arrived, and the step it arrived

    def send(self, k: int, value) -> None:
        self.line.append((k, value))

    def receive(self, k: int) -> tuple:
        """(the newest message sent at or before step k − delay, the step it arrived); (None, None) before the first."""
        while self.line and self.line[0][0] + self.steps <= k:
            sent, self.held = self.line.popleft()
            self.arrived = sent + self.steps
        return self.held, self.arrived

    def transmit(self, x: np.ndarray) -> np.ndarray:
        """The message's content: gain × x + noise."""
        out = x if self.gain == 1.0 else self.gain * x
        if self.noise > 0:
            out = out + self.rng.normal(0.0, self.noise, np.shape(x))
        return out


def _draw_push_times(world, window: tuple[float, float], seed: int) -> None:
    """Each push declared ``at=random`` gets its time, uniform in ``window``, from the run's seed; the world's
    declaration records the time drawn and the window."""
    rng = np.random.default_rng([seed, 7_001])
    pushes = iter(m for m in world.mechanisms if isinstance(m, PelvisPush))
    for i, p in enumerate(world.perturbations):
        if p.name != "push":
            continue
        push = next(pushes)
        if p.options["at"] == "random":
            push.start_time = round(float(rng.uniform(*window)), 3)
            drawn = {"at": push.start_time, "drawn_from_s": [round(float(v), 3) for v in window]}
            world.perturbations[i] = dataclasses.replace(p, options={**p.options, **drawn})


def build_model(sim: Simulator, command: str, lesions=(), planning=None):
    """The robot's model for ``sim`` (its joints, its sensors' declared noise; a task's own planning level), lesions
    applied in order."""
    model = valkyrie_hierarchy(sim.joints, sim.dt, sim.sensor_noise, command=command, planning=planning)
    return apply(model, lesions)


class Runner:
    """One run of ``task`` through the robot's model: :meth:`step` advances one physics step, :meth:`run` runs to
    the end and writes the summary. ``out_dir=False`` keeps nothing on disk (trials of a study)."""

    def __init__(self, task: Task, seed: int = 0, duration: float | None = None, perturbations=(),
                 lesions: list[Lesion] = (), out_dir=None, video=None):
        self.task, self.lesions = task, list(lesions)
        self.world = build_world(task.world, list(perturbations))
        start = task.start_place(self.world)
        if start is not None:
            self.world.start = tuple(float(v) for v in start)
        duration = task.duration(self.world) if duration is None else duration
        _draw_push_times(self.world, task.push_window(self.world, duration), seed)
        self.sim = sim = Simulator(self.world, seed=seed, pose=task.start_pose(seed))
        self.model = build_model(sim, task.command, self.lesions, task.planning_level())
        self.dt, self.period = sim.dt, STABILITY_PERIOD * sim.dt
        kinematics = RobotKinematics(sim.joints, task.payload_kg(sim))
        self.stability = StabilityBelief(self.model, kinematics, self.world.start[:2])
        task.setup(sim, kinematics, self.stability.estimator)  # (may refuse the task: before anything is staged)
        self.episode = Episode(task.name, sim, seed, duration, out_dir, video)
        self.joint = JointBelief(self.model, capacity=self.episode.steps)
        self.reflex = ReflexArc(*reflex_parameters(self.model), self.dt)
        self._imu_rows = np.zeros((STABILITY_PERIOD - 1, 7))  # the pelvis IMU between ticks (accelerometer, orientation)
        self.planning = task.planning(self.model, seed)
        self.up = MessageLine(_link(self.model, f"{JOINT}->{STABILITY}"), self.dt, seed)
        self.down = MessageLine(_link(self.model, f"{STABILITY}->{JOINT}"), self.dt, seed)
        self.stability_times, self.planning_log = [], records.TickLog()
        self.zmp_plan = np.zeros(2)  # (the first tick's prior is the initial one: no plan is read)
        self.held, self.arrived = None, 0  # the command the joint level holds, and the step it arrived
        self.k, self.steps = 0, self.episode.steps
        self.done = False

    def step(self) -> bool:
        """One 2 ms physics step through the levels; returns False once the run has ended (a fall, or the task)."""
        sim, joint, k = self.sim, self.joint, self.k
        phase = k % STABILITY_PERIOD
        tick = phase == 0
        if tick:
            if k:  # the pelvis IMU's samples since the last tick, their noise added at once, drive the leg odometry
                imu = sim.sensed_pelvis_imu(self._imu_rows)
                self.stability.estimator.imu_samples(imu[:, :3], imu[:, 3:], self.dt)
            prop = sim.sense()
            y_q, y_v = prop.q, prop.dq
        else:
            y_q, y_v = sim.sense_joints()
            sim.record_pelvis_imu(self._imu_rows[phase - 1])
        joint.update(y_q, y_v)
        if self.up.steps:
            self.up.send(k, (joint.q.copy(), joint.dq.copy()))
        if tick:
            self._stability_tick(prop, k)
        if self.down.steps:  # a conduction delay: the command that arrives now
            command, arrived = self.down.receive(k)
            if command is not None and command is not self.held:
                self._hold(command)
                self.arrived = arrived
        if self.held is None:  # before the first command arrives: hold where the joint level believes it is
            n = len(sim.joints)
            self._hold(Command(joint.q.copy(), np.zeros(n), np.zeros(n), _default_kd(sim), np.zeros(2), self.period))
            self.arrived = k
        remaining = self.period - (k - self.arrived + 1) * self.dt
        sim.step(self.reflex.command(joint.x, remaining))
        self.k = k = k + 1
        if not self.episode.after_step() or not self.task.after_step(sim) or k >= self.steps:
            self.done = True
        return not self.done

    def _stability_tick(self, prop, k: int) -> None:
        t, task = self.sim.time, self.task
        belief = (self.up.receive(k)[0] if self.up.steps else None) or (self.joint.q.copy(), self.joint.dq.copy())
        ascending = dataclasses.replace(prop, q=self.up.transmit(belief[0]), dq=self.up.transmit(belief[1]))
        first, st = self.stability.update(ascending, task.expected_contact(), self.zmp_plan)
        self.stability_times.append(t)
        task.perceive(ascending, st, t)
        if (k // STABILITY_PERIOD) % PLANNING_PERIOD == 0:  # (on the stability level's belief of this tick)
            self.planning_log.add(t, self.planning.update())
        arms = task.arms(ascending, st, t)
        command = task.legs(ascending, st, first, arms, t)
        if first is not None:
            self._check_actions(command, arms)
        self.zmp_plan = command.zmp
        down = self.down
        if down.gain != 1.0 or down.noise > 0:  # a lesioned descending message
            command = dataclasses.replace(command, q=down.transmit(command.q), dq=down.gain * command.dq,
                                          tau=down.gain * command.tau)
        if down.steps:
            down.send(k, command)
        else:
            self._hold(command)
            self.arrived = k

    def _hold(self, command: Command) -> None:
        self.held = command
        self.reflex.hold(command.q, command.dq, command.tau, command.kd)

    def _check_actions(self, command: Command, arms) -> None:
        """The host components' outputs against the model's declared actions ``legs`` and ``arms`` (first tick)."""
        level = self.model.level(STABILITY)
        n = len(self.sim.joints)
        legs = np.concatenate([command.q, command.dq, command.tau, command.kd, command.zmp])
        if legs.shape != (level.action_factors["legs"].dim,) or any(np.shape(v) != (n,) for v in (command.q, command.kd)):
            raise ValueError(f"task {self.task.name!r}: its legs component returned {legs.shape[0]} numbers; the model "
                             f"declares legs of dimension {level.action_factors['legs'].dim} (4 x {n} joints + 2)")
        if arms is not None and np.shape(arms) != (level.action_factors["arms"].dim,):
            raise ValueError(f"task {self.task.name!r}: its arms component returned shape {np.shape(arms)}; the model "
                             f"declares arms of dimension {level.action_factors['arms'].dim}")

    def run(self) -> dict:
        """Step to the end; returns the summary. Interrupted (Ctrl-C), the run so far is summarised, marked
        ``interrupted``, and the interrupt goes on; a failure leaves nothing written."""
        try:
            with self.episode.progress() as bar:
                while self.step():
                    if self.k % 250 == 0:
                        bar.update(250)
                bar.update(bar.total - bar.n)  # (a task that ends early ends its bar at 100 %)
        except KeyboardInterrupt:
            self.summary(interrupted=True)
            raise
        except BaseException:
            self.episode.discard()
            raise
        return self.summary()

    def readouts(self) -> dict:
        stability = {"time": np.array(self.stability_times), **self.stability.readouts()}
        return {JOINT: records.joint_series(self.joint, self.dt), STABILITY: stability, PLANNING: self.planning_log.series()}

    def summary(self, interrupted: bool = False) -> dict:
        success, fields = self.task.finish(self.sim, self.episode)
        if interrupted:
            fields["interrupted"] = True
        free_energy = records.write(self.episode.out, self.readouts(), self.world.perturbations)
        return self.episode.summary(
            success=success, rates_hz={JOINT: 1 / self.dt, STABILITY: 1 / self.period,
                                       PLANNING: 1 / (self.period * PLANNING_PERIOD)},
            lesions=[lesion.as_dict() for lesion in self.lesions], sensor_noise=self.sim.sensor_noise.as_dict(),
            free_energy=free_energy, **fields)


def run(task: Task, **kwargs) -> dict:
    """Run ``task`` through the robot's model (:class:`Runner`); returns the JSON summary."""
    return Runner(task, **kwargs).run()


def _default_kd(sim: Simulator) -> np.ndarray:
    from aihgm.components.impedance import default_gains

    return default_gains(sim.joints).kd.copy()


def _link(model, name: str):
    for link in model.links:
        if link.name == name:
            return link
    raise KeyError(name)


__all__ = ["ARM_JOINT_NAMES", "Command", "MessageLine", "Runner", "Task", "build_model", "run"]
