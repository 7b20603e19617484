"""Robot parameters: a planar chain of capsule links on spring hinges (the paper's N links with k1).

Pure data and validation; `mjlumen.model` turns it into MJCF.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from mjlumen.validation import Range

# The ranges of the chain's main parameters where the model is verified, each with the others at their
# defaults (``python -m train.verify_ranges``, ``tests/test_ranges.py``): steps settle, no link goes into
# the walls further than their deformation F/k2, nothing diverges, the heuristic reaches every goal. The
# damping, armature and servo gains are tuned for the defaults; away from them the model breaks.

N_LINKS_RANGE = Range(15, 60, integer=True)
"""Accepted link counts N (inclusive); shorter chains sink into the walls beyond F/k2 (and below 14 links
the chain is too short to reach the fixed setups' goals)."""

JOINT_STIFFNESS_RANGE = Range(7.5e-3, 0.025, "N·m/rad")
"""Accepted joint stiffness k1 [N·m/rad]; softer chains creep (settled far from quasi-static), stiffer ones
push the tip through the walls (the hinge damping is tuned to 1.6× critical at 0.02)."""

LINK_LENGTH_RANGE = Range(0.005, 0.005, "m")
"""Accepted link length [m]: only the default is verified (4.5 and 5.5 mm sink into the walls beyond F/k2)."""

LINK_RADIUS_RANGE = Range(1e-3, 2e-3, "m")
"""Accepted link radius [m]; thinner links go through the walls."""

ROBOT_RANGES: dict[str, Range] = {
    "n_links": N_LINKS_RANGE,
    "link_length": LINK_LENGTH_RANGE,
    "link_radius": LINK_RADIUS_RANGE,
    "joint_stiffness": JOINT_STIFFNESS_RANGE,
    "joint_damping": Range(1e-7, 10.0, "N·m·s/rad"),
    "joint_armature": Range(1e-9, 1.0, "kg·m²"),
    "bend_gain": Range(1e-5, 1e3, "N·m/rad"),
    "bend_torque_limit": Range(1.0, 100.0),
    "insertion_gain": Range(1e-2, 1e5, "N/m"),
    "insertion_force_limit": Range(1e-4, 100.0, "N"),
    "insertion_damping": Range(1e-4, 1e4, "N·s/m"),
    "insertion_armature": Range(1e-5, 100.0, "kg"),
    "joint_range": Range(0.0, math.pi / 2, "rad", open_low=True),
}
"""Allowed range of every numeric :class:`RobotParams` field except the two bounded by other fields (the
first four verified, the others wide bounds of what builds at all):
``bend_joints`` in [1, n_links − 1] and ``bend_limit`` in (0, bend_joints·joint_range]."""


@dataclass(frozen=True)
class RobotParams:
    """A planar serial chain: the paper's N links with a rotational spring k1 at every joint.

    Link ``i`` sits on ``hinge_i`` (axis z) at its proximal end; ``hinge_0`` connects the chain to the
    insertion carriage, which moves along the entry axis (+x) on the slide joint ``insertion``. The last
    ``bend_joints`` hinges form the steerable distal bending section: a fixed tendon sums their angles and
    a position actuator drives that sum (the tip bend angle).

    Attributes:
        n_links: number of links N.
        link_length: length of one link [m].
        link_radius: capsule radius of a link [m] (robot diameter is twice this).
        joint_stiffness: k1, rotational spring of every hinge [N·m/rad].
        joint_damping: viscous damping of every hinge [N·m·s/rad]; sets the settling speed, not the
            settled shape (the default is 1.6 × critical, 2·sqrt(k1·armature): overdamped enough that a
            link wedged between two wall capsules does not chatter).
        joint_armature: rotor inertia added to every hinge [kg·m²]; dominates the link inertia so that every
            joint relaxes at about the same rate, sqrt(k1/armature) = 63 rad/s, i.e. 0.32 rad per 5 ms
            timestep: fast settling, and explicit springs far from their stability limit (2 rad per step).
        joint_range: hinge limit, symmetric [rad].
        bend_joints: number of distal hinges coupled into the bending section.
        bend_limit: largest commanded tip bend, symmetric [rad].
        bend_torque_limit: largest torque of the bend servo, as a multiple of the torque that holds
            the full bend against the section's springs, k1·bend_limit/bend_joints; it bounds how hard a
            blocked tip can be driven into a wall.
        bend_gain: position-servo stiffness on the bend tendon [N·m/rad]; of the order of k1, so that the
            stiffest joint mode (k1 + bend_joints·bend_gain) stays stable at the model timestep. The servo
            also feeds forward the section's springs, so the free-space bend equals the command.
        insertion_gain: position-actuator stiffness of the insertion carriage [N/m].
        insertion_force_limit: largest force the carriage pushes or pulls with [N]; a blocked chain stalls
            instead of being driven through the wall (tissue safety, and no tunnelling).
        insertion_damping: viscous damping of the insertion slide [N·s/m]; with insertion_gain·timestep/
            damping = 1 the carriage reaches a free target in one substep (an overdamped, gradient-flow servo).
        insertion_armature: added mass of the insertion slide [kg]. ``implicitfast`` integrates the damping
            implicitly but solves the contacts with the bare mass matrix; with the carriage's mass far below
            damping·timestep (2.5e-4 kg against damping·timestep = 2.5e-3 kg at 5 ms, ratio 10) the contact impulses
            the solver asks for are 1/11 delivered and a chain pushed end-on into a wall swings in a limit
            cycle (2.5 mm, 60 ms period: 8 of 60 reset seeds never settled a two-action start in setup A).
            1e-3 kg (ratio 2.5) settles every one of them (``python -m train.bench_walls --cycles``).
    """

    n_links: int = 18
    link_length: float = 0.005
    link_radius: float = 0.001
    joint_stiffness: float = 0.02
    joint_damping: float = 0.001
    joint_armature: float = 5e-6
    joint_range: float = math.radians(45.0)
    bend_joints: int = 3
    bend_limit: float = math.radians(90.0)
    bend_gain: float = 0.02
    bend_torque_limit: float = 1.1
    insertion_gain: float = 100.0
    insertion_force_limit: float = 0.1
    insertion_damping: float = 0.5
    insertion_armature: float = 1e-3

    def __post_init__(self) -> None:
        self.validate()

    @property
    def length(self) -> float:
        """Total chain length [m]."""
        return self.n_links * self.link_length

    @property
    def max_bend(self) -> float:
        """Largest tip bend the bending section's hinge limits allow, bend_joints × joint_range [rad]."""
        return self.bend_joints * self.joint_range

    @property
    def diameter(self) -> float:
        """Robot diameter [m]."""
        return 2.0 * self.link_radius

    def validate(self) -> None:
        """Normalise numpy numbers to int/float; raise naming the parameter, its value and the allowed range.

        Raises:
            TypeError: a field is not a number (bool, str, None …), or not an integer where one is needed.
            ValueError: a field is not finite or outside its range (:data:`ROBOT_RANGES`, and the relations
                between fields checked below).
        """
        for name, allowed in ROBOT_RANGES.items():
            object.__setattr__(self, name, allowed.check(name, getattr(self, name)))
        object.__setattr__(
            self, "bend_joints", Range(1, self.n_links - 1, integer=True).check("bend_joints", self.bend_joints)
        )
        bend_limit = Range(0.0, "max_bend", "rad", open_low=True)
        try:
            object.__setattr__(self, "bend_limit", bend_limit.check("bend_limit", self.bend_limit, robot=self))
        except ValueError as error:
            product = f"{self.bend_joints}*{self.joint_range:.6g}"
            raise ValueError(f"{error} (max_bend = bend_joints*joint_range = {product})") from None
        if not 2 * self.link_radius < self.link_length:
            raise ValueError(
                f"link_radius={self.link_radius!r} m: must be below link_length/2={self.link_length / 2:g} m"
            )

    def replace(self, **changes: float | int) -> RobotParams:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)
