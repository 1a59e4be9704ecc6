"""The style distance from the movements' onsets: a policy that makes the recorded movement without the clip's
lead-in of rest is as close as can be, where the plain distance charges it for not waiting."""

import numpy as np

from deixis.evaluation.protocol import ONSET_TRAVEL_M, aligned_style_distance, movement_onset


def recorded(wait_steps, moving_steps=30, bodies=5):
    """A (T, B, 3) path: still for ``wait_steps``, then every body moves 0.5 m along x (minimum jerk)."""
    s = np.linspace(0.0, 1.0, moving_steps)
    stroke = 0.5 * (10 * s**3 - 15 * s**4 + 6 * s**5)
    x = np.concatenate([np.zeros(wait_steps), stroke, np.full(10, 0.5)])
    path = np.zeros((len(x), bodies, 3))
    path[..., 0] = x[:, None]
    return path


def test_onset_is_the_first_step_past_the_travel_threshold():
    path = recorded(12)[:, 0]
    k = movement_onset(path)
    assert np.linalg.norm(path[k] - path[0]) > ONSET_TRAVEL_M >= np.linalg.norm(path[k - 1] - path[0])
    assert 12 < k < 12 + 30
    assert movement_onset(np.zeros((20, 3))) == 20  # never moves


def test_the_same_movement_without_the_wait_is_at_distance_zero_from_the_onsets():
    ref = recorded(12)
    at_once = np.concatenate([ref[12:], np.repeat(ref[-1:], 12, axis=0)])  # the same stroke, begun at t = 0
    plain = np.linalg.norm(at_once - ref, axis=-1).mean()
    aligned = aligned_style_distance(at_once, ref, movement_onset(at_once[:, 0]), movement_onset(ref[:, 0]))
    assert plain > 0.05
    assert aligned < 1e-12


def test_a_different_stroke_stays_apart_from_the_onsets():
    ref, fast = recorded(12), recorded(0, moving_steps=10)  # three times faster, and no wait
    fast = np.concatenate([fast, np.repeat(fast[-1:], len(ref) - len(fast), axis=0)])
    aligned = aligned_style_distance(fast, ref, movement_onset(fast[:, 0]), movement_onset(ref[:, 0]))
    assert aligned > 0.02
    # a sim that never moves is compared, from the reference's onset, with its last (rest) pose
    still = np.zeros_like(ref)
    assert aligned_style_distance(still, ref, movement_onset(still[:, 0]), movement_onset(ref[:, 0])) > 0.3
