"""Wall compliance: how the wall stiffness k2 [N/m] maps to MuJoCo's soft-contact settings.

MuJoCo's soft contact is a spring-damper on the *constraint acceleration*: with impedance d, solref
(timeconst τ, dampratio ζ) and the constraint's diagonal inverse inertia A (for a contact MuJoCo uses the
constant approximation ``A = body_invweight0`` of the two bodies, computed once at qpos0), a contact at rest
carries the force

    F = Δ / ((1 − d) · τ² · ζ² · A),        i.e.   k2 = 1 / ((1 − d) · τ² · ζ² · A)   [N/m].

(derivation: at rest the solver's regularisation R = A·(1−d)/d balances the reference acceleration
k·d·Δ with k = 1/(d²τ²ζ²), so Δ = R·F/(k·d).) A depends on the link: a distal link swings on long lever
arms and is light, a proximal one heavy: A = 244–1945 1/kg along the default chain (``python -m
train.calibrate_walls``, first table). So every link
geom gets its own impedance and time constant, solved from its A for the wanted k2 (the link geoms have a
higher ``priority`` than the walls, so theirs are the settings used):

- τ = ``CONTACT_TIMECONST_STEPS`` × timestep (the fastest time constant that stays stable),
  ζ = ``CONTACT_DAMPRATIO`` and d = 1 − 1/(k2·τ²·ζ²·A), the usual case;
- where that d falls below ``MIN_IMPEDANCE`` (heavy proximal links: the contact would be too stiff even
  at low impedance) d is held there and τ grows instead: τ = sqrt(1/((1 − d)·k2·ζ²·A));
- where it exceeds ``MAX_IMPEDANCE`` the wall cannot be made that stiff at this timestep: a ValueError
  names the largest k2 the model supports.

Because A is the constant MuJoCo itself uses, the map is exact at rest and independent of the chain's
configuration; ``tests/test_physics.py`` holds Δ = F/k2 within 2% at several links, and
``python -m train.calibrate_walls`` prints the measured stiffness link by link.
"""

from __future__ import annotations

import numpy as np

from mjlumen.validation import Range

WALL_STIFFNESS_RANGE = Range(300.0, 2000.0, "N/m")
"""Accepted wall stiffness k2 [N/m]: where the model is verified (``python -m train.verify_ranges``,
``tests/test_ranges.py``). Softer walls deform by F/k2 up to their 4 mm thickness under the bend servo
(the tip goes through, by the model's own physics); stiffer ones let links sink further than F/k2 (the
contact cannot react within its time constant of 2 timesteps) and steps stop settling. Far above lies
the largest k2 the soft contact can represent at all, 1/((1 − MAX_IMPEDANCE)·(2·timestep)²·ζ²·A) for the
lightest link (the tip's A = 1945 /kg): 3.570e4 N/m for the default robot at 5 ms, refused below."""

SOLIMP_WIDTH = 0.001
"""solimp width [m]; irrelevant with d0 = dwidth (constant impedance), kept for MuJoCo's solimp vector."""

CONTACT_TIMECONST_STEPS = 2.0
"""Contact time constant τ in timesteps; MuJoCo recommends τ ≥ 2·timestep for stability."""

CONTACT_DAMPRATIO = 1.2
"""Contact damping ratio ζ of the reference dynamics. Above 1 damps chatter of a link wedged between walls; the
closer to 1, the faster a penetration relaxes onto its spring (slow pole (1 − sqrt(1 − 1/ζ²))/τ: 22 ms at
ζ = 1.2, 39 ms at 1.5), which a settled step waits for (:data:`mjlumen.physics.WALL_RELAX_TOLERANCE`). Measured
by ``python -m train.bench_walls``: ζ = 1.5 needs 32 substeps a step, 1.2 needs 24, 1.0 needs 21 but leaves
0.4% of the steps unsettled (chatter)."""

MIN_IMPEDANCE = 0.05
"""Lowest impedance d used; heavier contacts get a longer time constant instead."""

MAX_IMPEDANCE = 0.9999
"""MuJoCo's largest impedance; a k2 that would need more is refused."""


def link_contact_settings(
    wall_stiffness: float, invweight: np.ndarray, timestep: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-link solref (τ, ζ) and solimp making every link-wall contact k2 [N/m] stiff at rest.

    Args:
        wall_stiffness: k2 [N/m].
        invweight: translational ``body_invweight0`` of each link body [1/kg].
        timestep: model timestep [s].

    Returns:
        solref (n, 2) and solimp (n, 5) arrays for the link geoms.
    """
    wall_stiffness = WALL_STIFFNESS_RANGE.check("wall_stiffness", wall_stiffness)
    invweight = np.asarray(invweight, dtype=float)
    timeconst = np.full(invweight.shape, CONTACT_TIMECONST_STEPS * timestep)
    one_minus_d = 1.0 / (wall_stiffness * timeconst**2 * CONTACT_DAMPRATIO**2 * invweight)
    too_stiff = one_minus_d < 1.0 - MAX_IMPEDANCE
    if too_stiff.any():
        largest = (1.0 / ((1.0 - MAX_IMPEDANCE) * timeconst**2 * CONTACT_DAMPRATIO**2 * invweight)).min()
        raise ValueError(
            f"wall_stiffness={wall_stiffness:g} N/m: above the largest wall stiffness this robot supports at "
            f"timestep={timestep:g} s, {largest:.4g} N/m (raise the joint armature or lower the timestep)"
        )
    heavy = one_minus_d > 1.0 - MIN_IMPEDANCE
    one_minus_d[heavy] = 1.0 - MIN_IMPEDANCE
    timeconst[heavy] = np.sqrt(1.0 / (one_minus_d[heavy] * wall_stiffness * CONTACT_DAMPRATIO**2 * invweight[heavy]))
    impedance = 1.0 - one_minus_d
    solref = np.stack([timeconst, np.full_like(timeconst, CONTACT_DAMPRATIO)], axis=1)
    solimp = np.stack(
        [
            impedance,
            impedance,
            np.full_like(impedance, SOLIMP_WIDTH),
            np.full_like(impedance, 0.5),
            np.full_like(impedance, 2.0),
        ],
        axis=1,
    )
    return solref, solimp
