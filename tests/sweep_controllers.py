"""Controller factories that the sweep tests name as ``tests.sweep_controllers:NAME``."""

import numpy as np


def no_feedback(robot, reference):
    """Feedforward alone: the offset is never corrected."""
    return lambda t, x: np.zeros(robot.n_wheels)


def position_feedback(robot, reference):
    """A proportional correction of the position error in the robot's frame (volts per metre)."""
    dirs = np.asarray(robot.directions)  # each wheel's drive direction in the body frame

    def k(t, x):
        err = reference.pose(np.array([t]))[:2, 0] - x[:2]
        c, s = np.cos(x[2]), np.sin(x[2])
        body = np.array([c * err[0] + s * err[1], -s * err[0] + c * err[1]])
        return 40.0 * dirs @ body

    return k


def nan_output(robot, reference):
    return lambda t, x: np.full(robot.n_wheels, np.nan)


def broken_factory(robot, reference):
    raise RuntimeError("no gains for this robot")
