"""Robot parameters: a planar chain of capsule links on spring hinges (the paper's N links with k1).

Pure data and validation; `mjlumen.model` turns it into MJCF.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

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
``bend_joints`` in [1, n_links − 1] and ``bend_limit`` in (0, bend_joints·joint_range]; ``tip_links`` in
[0, n_links − 1] and, with tip links, ``tip_link_length`` in ``TIP_LINK_LENGTH_RANGE`` (0 without)."""

TIP_LINK_LENGTH_RANGE = Range(1e-3, 0.005, "m")
"""Length [m] of the distal links of a graded chain (:attr:`RobotParams.tip_links`)."""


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
    tip_links: int = 0
    tip_link_length: float = 0.0

    RANGES: ClassVar[dict[str, Range]] = ROBOT_RANGES
    """The ranges :meth:`validate` checks (a subclass for another use may verify others)."""

    def __post_init__(self) -> None:
        self.validate()

    @property
    def link_lengths(self) -> tuple[float, ...]:
        """Length [m] of every link, proximal first: ``link_length``, the last ``tip_links`` ``tip_link_length``."""
        return (self.link_length,) * (self.n_links - self.tip_links) + (self.tip_link_length,) * self.tip_links

    @property
    def tip_section_length(self) -> float:
        """Length [m] of one link of the bending section (the distal links)."""
        return self.tip_link_length if self.tip_links else self.link_length

    @property
    def length(self) -> float:
        """Total chain length [m]."""
        if not self.tip_links:
            return self.n_links * self.link_length
        return (self.n_links - self.tip_links) * self.link_length + self.tip_links * self.tip_link_length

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
        for name, allowed in type(self).RANGES.items():
            object.__setattr__(self, name, allowed.check(name, getattr(self, name)))
        tip_links = Range(0, self.n_links - 1, integer=True).check("tip_links", self.tip_links)
        object.__setattr__(self, "tip_links", tip_links)
        # A real number either way (a bool or a string is a TypeError even where it would equal 0), then its range.
        tip_link_length = float(Range(0.0, math.inf, "m").check("tip_link_length", self.tip_link_length))
        if tip_links:
            try:
                tip_link_length = float(TIP_LINK_LENGTH_RANGE.check("tip_link_length", tip_link_length))
            except ValueError as error:
                raise ValueError(f"{error} (with tip_links={tip_links})") from None
        elif tip_link_length != 0.0:
            raise ValueError(f"tip_link_length={tip_link_length!r}: must be 0 without tip_links (tip_links=0)")
        object.__setattr__(self, "tip_link_length", tip_link_length)
        object.__setattr__(
            self, "bend_joints", Range(1, self.n_links - 1, integer=True).check("bend_joints", self.bend_joints)
        )
        bend_limit = Range(0.0, "max_bend", "rad", open_low=True)
        try:
            object.__setattr__(self, "bend_limit", bend_limit.check("bend_limit", self.bend_limit, robot=self))
        except ValueError as error:
            product = f"{self.bend_joints}*{self.joint_range:.6g}"
            raise ValueError(f"{error} (max_bend = bend_joints*joint_range = {product})") from None
        shortest = min(self.link_lengths)
        if not 2 * self.link_radius < shortest:
            raise ValueError(
                f"link_radius={self.link_radius!r} m: must be below half the shortest link, {shortest / 2:g} m"
            )

    def replace(self, **changes: float | int) -> RobotParams:
        """A copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)


TREE_ROBOT_RANGES: dict[str, Range] = {
    **ROBOT_RANGES,
    "n_links": Range(15, 80, integer=True),
    "link_length": Range(1.5e-3, 0.005, "m"),
    "link_radius": Range(4e-4, 1e-3, "m"),
    "joint_stiffness": Range(1e-3, 0.025, "N·m/rad"),
}
"""The ranges of :class:`TreeRobotParams`: thinner, shorter and softer links than the lumen's verified chain
(:data:`ROBOT_RANGES`), and up to 80 links, for airway trees of up to generation 10."""


@dataclass(frozen=True)
class TreeRobotParams(RobotParams):
    """The default robot of the airway-tree envs: a thin steerable catheter that reaches generation-10 targets.

    A 1.0 mm wide chain: in the planar tree the narrowest airway on a depth-8 path (generation 10, Weibel's
    1.30 mm, 1.17 mm at the draws' low end) must be wider than ``TREE_CLEARANCE_FACTOR`` = 1.15 × the robot.
    No commercial bronchoscope is that thin: ultrathin bronchoscopes are 2.8-3.0 mm wide (Olympus BF-MP190F,
    3.0 mm, 1.7 mm channel) and robotic bronchoscopy catheters 3.5-4.2 mm (Intuitive Ion, 3.5 mm with a 2.0 mm
    working channel; Auris Monarch, 4.2 mm scope in a 6 mm sheath): wider than the airways of generation 7
    and beyond (2.3 mm and less in Weibel's model). What goes deeper is an instrument passed through such a
    working channel: this chain models a steerable microcatheter of about 3 Fr (1.0 mm; vascular
    microcatheters are 1.7-3 Fr) extended from the channel, whose bending section is a few links at the tip.
    Its geometry follows issue 12's prototype, which reached the generation-8 target in 20 of 20 trees with a
    pursuit controller:

    - 60 links (131 mm, longer than every depth-8 path the generator draws, 73-97 mm): 57 × 2.2 mm, the last 3
      of 2.0 mm (the 3-hinge bending section, 6 mm: a longer one misses turns into short distal segments);
    - k1 = 2.8e-3 N·m/rad on every hinge: the lumen chain's bending stiffness EI = k1·l scaled by diameter⁴
      (0.02 N·m/rad × (1/2)⁴ × 5/2.2 mm);
    - armature 1.75e-7 kg·m² and damping 7e-5 N·m·s/rad: √(k1/armature) = 126 rad/s, twice the lumen
      chain's 63 rad/s, so that a hinge relaxes as far per 2.5 ms substep (0.32 rad) as the lumen chain's per
      5 ms one, and 1.6× critical damping as the lumen chain's (the statics, k1 and the bend servo's gain k1,
      are not changed; the dynamics only sets how many substeps a step needs to settle: about a fifth fewer
      than with the lumen chain's 7e-7 and 1.4e-4, ``python -m train.tree_settle_levers``);
    - timestep 2.5 ms (the tree envs' default; at 5 ms thin tips wedge at the sheath exit and chatter).

    These defaults are the full-length design: the whole chain from the generation-2 root at every depth. The
    tree envs' default is the sheath design (:func:`sheathed_catheter`): the same hinges and width, only the
    catheter's free length beyond a bronchoscope parked in the tree's root (generation 4 at depth 8), 15 × 2 mm
    distal links then 5 mm ones, 25 links at depth 8 (a substep costs about links^1.6); this class with the
    env's ``sheath_generation=2`` is the full-length design.
    """

    n_links: int = 60
    link_length: float = 0.0022
    link_radius: float = 0.0005
    joint_stiffness: float = 2.8e-3
    joint_damping: float = 7e-5
    joint_armature: float = 1.75e-7
    bend_gain: float = 2.8e-3
    tip_links: int = 3
    tip_link_length: float = 0.002

    RANGES: ClassVar[dict[str, Range]] = TREE_ROBOT_RANGES


CATHETER_TIP_LINKS = 15
"""Distal links of :func:`sheathed_catheter` (2 mm each, 30 mm: the part that reaches generations 8-10)."""

CATHETER_TIP_LINK_LENGTH = 0.002
"""Length [m] of a distal link of :func:`sheathed_catheter` (the bending section's links, as TreeRobotParams')."""

CATHETER_LINK_LENGTH = 0.005
"""Length [m] of a proximal link of :func:`sheathed_catheter` (in the wider airways just past the scope)."""

FREE_LENGTH_RANGE = Range(
    CATHETER_TIP_LINKS * CATHETER_TIP_LINK_LENGTH + CATHETER_LINK_LENGTH,
    CATHETER_TIP_LINKS * CATHETER_TIP_LINK_LENGTH + (80 - CATHETER_TIP_LINKS) * CATHETER_LINK_LENGTH,
    "m",
)
"""Accepted free length [m] of :func:`sheathed_catheter` (1 to 65 proximal links: at most 80 links)."""


def sheathed_catheter(free_length: float) -> TreeRobotParams:
    """The tree envs' default robot (the sheath design): the free part of a 1.0 mm catheter extended from a
    bronchoscope parked in the tree's root airway, at least ``free_length`` [m] long (the longest path it must
    cover beyond the scope).

    Robotic bronchoscopy drives a 3.5-4.2 mm scope (Intuitive Ion, Auris Monarch) to a generation 3-5 airway and
    extends only a thin tool through its working channel beyond it; the part of the tool inside the scope is
    held straight there and costs nothing worth simulating. So only the length that can leave the scope is a
    chain, graded along its length: ``CATHETER_TIP_LINKS`` = 15 distal links of 2 mm (30 mm, the narrow
    generations 8-10 of a depth-8 path; the last 3 the bending section, as :class:`TreeRobotParams`), then as
    many 5 mm links as the rest of ``free_length`` needs (the wider airways just past the scope). The hinges,
    width, damping and servos are :class:`TreeRobotParams`' (k1 = 2.8e-3 N·m/rad on every hinge, so a 5 mm link's
    segment is 2.3 × stiffer in bending than the 2.2 mm chain's). A substep costs about links^1.6 (issue 12):
    25 links for an 80 mm free length against the full-length design's 60.

    Raises:
        ValueError: ``free_length`` outside :data:`FREE_LENGTH_RANGE` (named with its value and the range).
    """
    free_length = FREE_LENGTH_RANGE.check("free_length", free_length)
    tip = CATHETER_TIP_LINKS * CATHETER_TIP_LINK_LENGTH
    proximal = max(1, math.ceil((free_length - tip) / CATHETER_LINK_LENGTH - 1e-9))
    return TreeRobotParams(
        n_links=proximal + CATHETER_TIP_LINKS,
        link_length=CATHETER_LINK_LENGTH,
        tip_links=CATHETER_TIP_LINKS,
        tip_link_length=CATHETER_TIP_LINK_LENGTH,
    )
