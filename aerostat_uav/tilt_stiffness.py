"""A tilt stiffness: the lumped restoring moment the real flights' forecasts ask for (issue 10).

One function, as ``motor_lag`` holds the differential motor lag: the effect is no physics of the
rigid body or its rotors but the tilt-following part of a closed-loop flight's attitude that the
model's answer to the logged PWM lacks (docs/validation.md §3b, docs/tilt-stiffness.md; docs/model.md §3). The plant
applies it (``plant.make_plant_rhs``, folded into the pendulum arm); the field is
``EffectSettings.tilt_stiffness_nm``, the fit parameter ``tilt_stiffness_nm``.
"""

from __future__ import annotations

__all__ = ["tilt_restoring_moment"]


def tilt_restoring_moment(stiffness, down_body):
    """Moment of a tilt stiffness: ``K (ẑ × ĝ) = K (−ĝ_y, ĝ_x, 0)`` in body axes. [N m]

    ``ĝ`` (``down_body``) is the world's down direction in body axes, so a right-wing-down
    roll φ gives ``ĝ_y = sin φ cos θ`` and a left-rolling moment ``−K sin φ cos θ``; a nose-up
    pitch θ gives ``ĝ_x = −sin θ`` and a nose-down moment ``−K sin θ``. It has the form of a
    pendulum's moment, that of a weight hung ``K / W`` below the body origin (the plant's
    gravity–buoyancy term, ``(0, 0, arm_z) × ĝ``, is the same with ``K = arm_z``), but it
    stands for no weight or buoyancy: it is the lumped tilt-proportional part of what a
    closed-loop flight's attitude does beyond the model's answer to its PWM (docs/validation.md
    §3b: the residual of the held-out forecast follows the tilt at the window's start). Its
    physical source is not identified by these flights; ``K`` is fitted. ``stiffness`` [N m].
    """
    return -stiffness * down_body[1], stiffness * down_body[0], 0.0
