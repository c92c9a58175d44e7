"""Gait measures of a ground episode, and the rule that says whether it walks.

Distance alone does not make a walk: a robot can shuffle forward on its
knees, drag a leg or hop on two feet. ``measure`` turns a recorded
``Episode`` into per-episode statistics (all from the record, by forward
kinematics, never from a live space):

* ``stance``: per foot LF RF LH RH, the share of control steps its contact
  disc is on the floor (lower than ``CONTACT_HEIGHT``);
* ``shin_contact``: the share of steps at which any thigh or shank capsule
  touches the floor (its lowest point lower than ``CONTACT_HEIGHT``);
* ``torso_kept``: the share of steps at which the torso centre is at least
  ``criteria.torso_height`` x the standing height;
* ``speed``: forward torso displacement / episode length (m/s), and ``fell``.

``walks(measures, criteria)`` is then a pure rule on those numbers, so each
threshold is tested on hand-made statistics.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from legged.quadruped.body import hip_anchor, segment_lengths, standing_height
from legged.quadruped.episode import Episode
from legged.quadruped.spec import N_JOINT_TYPES, N_LEGS, QuadrupedSpec

CONTACT_HEIGHT = 0.003   # m, a foot or leg part lower than this touches the floor [default]


class GaitCriteria(NamedTuple):
    """Thresholds of "walks" [default; chosen on the tuning seed, see docs/quadruped.md §4]."""

    min_speed: float = 0.0125       # m/s forward: 0.10 m in 8 s
    foot_used: float = 0.10         # every foot on the floor at least this share of steps
    max_shin_contact: float = 0.10  # thighs and shanks touch the floor at most this share
    torso_height: float = 0.75      # fraction of the standing height counted as "kept";
    #                                 above the 0.70 at which a limp robot rests on its stops
    min_torso_kept: float = 0.90    # share of steps the torso must be kept that high


CRITERIA = GaitCriteria()


class GaitMeasures(NamedTuple):
    """Statistics of one ground episode (see the module docstring)."""

    speed: float                  # m/s
    distance: float               # m
    fell: bool
    stance: tuple[float, float, float, float]
    shin_contact: float
    torso_kept: float


def footfalls(ep: Episode) -> np.ndarray:
    """Bool (n, 4): foot disc on the floor at each control step."""
    return ep.foot_heights < CONTACT_HEIGHT


def leg_part_heights(ep: Episode, spec: QuadrupedSpec) -> np.ndarray:
    """(n, 4, 2): lowest point (m) of the thigh and of the shank capsule of every leg."""
    n = ep.n_steps
    out = np.zeros((n, N_LEGS, 2))
    lengths = segment_lengths(spec)
    r = spec.leg_radius
    for k in range(n):
        x, y, pitch = ep.torso[k]
        c, s = math.cos(pitch), math.sin(pitch)
        for leg in range(N_LEGS):
            hx, hy = hip_anchor(spec, leg)
            py = y + s * hx + c * hy
            absolute = pitch
            for t in range(2):                       # thigh, shank
                absolute += ep.angles[k, leg * N_JOINT_TYPES + t]
                qy = py - lengths[t] * math.cos(absolute)
                out[k, leg, t] = min(py, qy) - r
                py = qy
    return out


def measure(ep: Episode, spec: QuadrupedSpec,
            criteria: GaitCriteria = CRITERIA) -> GaitMeasures:
    """Gait statistics of a ground episode (an empty episode gets zeros)."""
    if ep.n_steps == 0:
        return GaitMeasures(0.0, 0.0, bool(ep.fell), (0.0, 0.0, 0.0, 0.0), 0.0, 0.0)
    stance = footfalls(ep).mean(axis=0)
    parts = leg_part_heights(ep, spec)
    shin = float(np.mean(np.any(parts.reshape(ep.n_steps, -1) < CONTACT_HEIGHT, axis=1)))
    kept = float(np.mean(ep.torso[:, 1] >= criteria.torso_height * standing_height(spec)))
    duration = ep.n_steps * ep.dt
    return GaitMeasures(ep.distance / duration, ep.distance, bool(ep.fell),
                        tuple(float(v) for v in stance), shin, kept)


def walks(m: GaitMeasures, criteria: GaitCriteria = CRITERIA) -> bool:
    """True if the episode is a walk: upright, forward, on four feet, not on its knees."""
    return (not m.fell
            and m.speed >= criteria.min_speed
            and min(m.stance) >= criteria.foot_used
            and m.shin_contact <= criteria.max_shin_contact
            and m.torso_kept >= criteria.min_torso_kept)


def failed_criteria(m: GaitMeasures, criteria: GaitCriteria = CRITERIA) -> list[str]:
    """Names of the criteria ``m`` fails (empty if it walks), for reports."""
    out = []
    if m.fell:
        out.append("fell")
    if m.speed < criteria.min_speed:
        out.append("speed")
    if min(m.stance) < criteria.foot_used:
        out.append("feet")
    if m.shin_contact > criteria.max_shin_contact:
        out.append("shin")
    if m.torso_kept < criteria.min_torso_kept:
        out.append("torso")
    return out
