"""Reward terms of the pointing environment against hand-computed values."""

import numpy as np
import pytest

from deixis import transforms as tf
from deixis.sim import rewards as rw


def _ray_at(angle_deg: float):
    """Forearm along +x ending at the origin, target 1 m away at ``angle_deg`` from the ray."""
    a = np.radians(angle_deg)
    return np.array([-1.0, 0, 0]), np.zeros(3), np.array([np.cos(a), np.sin(a), 0.0])


@pytest.mark.parametrize("angle, expected", [(0, (np.e - 1) / np.e), (90, (np.exp(0.5) - 1) / np.e), (180, 0.0)])
def test_pointing_reward_paper_variant(angle, expected):
    reward, got_angle = rw.pointing_task_reward(*_ray_at(angle))
    assert got_angle == pytest.approx(np.radians(angle), abs=1e-12)
    assert reward == pytest.approx(expected, abs=1e-12)


def test_pointing_reward_normalised_variant_peaks_at_one():
    reward, _ = rw.pointing_task_reward(*_ray_at(0), variant="normalised")
    assert reward == pytest.approx(1.0)
    reward, _ = rw.pointing_task_reward(*_ray_at(90), variant="normalised")
    assert reward == pytest.approx((np.exp(0.5) - 1) / (np.e - 1))


def test_rotation_angle_small_and_near_pi():
    eye = np.eye(3)
    for angle in (1e-7, 0.3, np.pi - 1e-6):
        r = tf.axis_angle_to_mat(np.array([0.0, 0.6, 0.8]), angle)
        assert rw.rotation_angle(eye, r) == pytest.approx(angle, rel=1e-6, abs=1e-12)


def test_pose_reward_hand_computed():
    ref = np.broadcast_to(np.eye(3), (2, 14, 3, 3)).copy()
    sim = ref.copy()
    sim[1, 3] = tf.axis_angle_to_mat(np.array([0.0, 0.0, 1.0]), 0.1)
    sim[1, 7] = tf.axis_angle_to_mat(np.array([1.0, 0.0, 0.0]), -0.2)
    got = rw.pose_reward(sim, ref, scale=2.0)
    assert got[0] == pytest.approx(1.0)
    assert got[1] == pytest.approx(np.exp(-2.0 * (0.01 + 0.04)))


def test_velocity_end_effector_com_rewards_hand_computed():
    assert rw.velocity_reward(np.array([1.0, 2.0]), np.array([0.0, 0.0]), 0.1) == pytest.approx(np.exp(-0.5))
    ee_sim = np.zeros((1, 4, 3))
    ee_ref = ee_sim.copy()
    ee_ref[0, 2] = [0.1, 0.0, 0.0]
    assert rw.end_effector_reward(ee_sim, ee_ref, 40.0)[0] == pytest.approx(np.exp(-0.4))
    assert rw.com_reward(np.zeros(3), np.array([0.0, 0.0, 0.2]), 10.0) == pytest.approx(np.exp(-0.4))


def test_weighted_rewards():
    terms = {"a": np.array([1.0]), "b": np.array([0.5])}
    assert rw.weighted_sum(terms, {"a": 0.65, "b": 0.1})[0] == pytest.approx(0.7)


def _pointer(tips, eye=(0.0, 0.0, 0.6)):
    """Poses (N) whose right and left hands both have shoulder at the origin and fingertip ``tips`` (N, 3)."""
    from deixis.body import Pose, humanoid

    h = humanoid()
    tips = np.asarray(tips, float)
    n = len(tips)
    body = np.zeros((n, len(h.body_names), 3))
    sites = np.zeros((n, len(h.site_names), 3))
    sites[:, h.site("eye")] = eye
    for hand in ("right", "left"):
        sites[:, h.site(f"{hand}_fingertip")] = tips
    rot = np.broadcast_to(np.eye(3), body.shape + (3,))
    return Pose(body, rot, sites, np.broadcast_to(np.eye(3), sites.shape + (3,)))


def test_legibility_is_the_bayes_observers_posterior_of_the_target_with_masked_distractors_left_out():
    from deixis.body import HANDS
    from deixis.observer import observe

    pose = _pointer([[0.6, 0.0, 0.0], [0.5, 0.2, 0.1]])
    hands = np.array([0, 1])
    target = np.array([[3.0, 0.0, 0.3], [2.5, 1.0, 0.3]])
    distractors = np.array([[[3.0, 0.3, 0.3], [3.0, -0.5, 0.0]], [[2.5, 1.3, 0.5], [2.0, 0.5, 0.0]]])
    got = rw.legibility_reward(pose, hands, target, distractors)
    for i in range(2):
        objects = np.concatenate([target[i : i + 1], distractors[i]])
        assert got[i] == pytest.approx(observe(pose[i : i + 1], HANDS[hands[i]], objects, "bayes")[0, 0], rel=1e-12)
    # masking a distractor out is reading the scene without it; with none left the target is certain
    mask = np.array([[True, False], [False, False]])
    masked = rw.legibility_reward(pose, hands, target, distractors, mask=mask)
    alone = observe(pose[:1], HANDS[0], np.concatenate([target[:1], distractors[0, :1]]), "bayes")[0, 0]
    assert masked[0] == pytest.approx(alone, rel=1e-12) and masked[1] == 1.0
    wider = rw.legibility_reward(pose, hands, target, distractors, sd_deg=6.0)
    assert np.all(np.abs(wider - 1 / 3) < np.abs(got - 1 / 3))  # a vaguer observer is nearer uniform
    assert rw.legibility_from_angles(np.zeros((0, 3))).shape == (0,)


def test_legibility_from_angles_is_the_von_mises_softmax_over_the_target_column():
    angles = np.radians([[1.0, 3.0, 8.0], [5.0, 2.0, 2.0]])
    kappa = 1.0 / np.radians(3.0) ** 2
    logits = kappa * np.cos(angles)
    expected = np.exp(logits[:, 0]) / np.exp(logits).sum(axis=1)
    np.testing.assert_allclose(rw.legibility_from_angles(angles), expected, rtol=1e-12)
    mask = np.array([[True, False], [False, True]])
    np.testing.assert_allclose(rw.legibility_from_angles(angles, mask), [
        np.exp(logits[0, 0]) / np.exp(logits[0, :2]).sum(), np.exp(logits[1, 0]) / np.exp(logits[1, [0, 2]]).sum()],
        rtol=1e-12)


def test_reading_angles_honour_an_explicit_eye_weight():
    pose = _pointer([[0.6, 0.0, 0.0]])
    target = np.array([[[3.0, 0.0, 0.0]]])
    facing_arm = rw.reading_angles(pose, np.array([0]), target, "facing", eye_weight=0.0)[0, 0]
    assert np.degrees(facing_arm) == pytest.approx(3.0, abs=1e-9)  # the biased arm line alone
    facing = rw.reading_angles(pose, np.array([0]), target, "facing")[0, 0]
    assert np.degrees(facing) > 3.0  # the default half-and-half mix adds the eye line, 45 degrees down


def test_legibility_reads_from_the_given_viewpoint_and_stays_finite_under_a_sharp_spread():
    from deixis.observer import observe

    pose = _pointer([[0.6, 0.0, 0.0], [-0.6, 0.0, 0.0]])  # the second points away from everything
    target = np.array([[3.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    distractors = np.array([[[3.0, 0.3, 0.0]], [[3.0, 0.3, 0.0]]])
    beside = rw.legibility_reward(pose, np.array([0, 0]), target, distractors, view="beside", sd_deg=1.0)
    for i in range(2):
        objects = np.concatenate([target[i : i + 1], distractors[i]])
        expected = observe(pose[i : i + 1], "right", objects, "bayes", "beside", sd_deg=1.0)[0, 0]
        assert beside[i] == pytest.approx(expected, rel=1e-9)
    assert np.all(np.isfinite(beside)) and beside[0] > 0.99
    near = np.array([[[3.0, 0.1, 0.1]], [[3.0, 0.1, 0.1]]])  # close enough that the reading line matters
    views = [rw.legibility_reward(pose[:1], np.array([0]), target[:1], near[:1], view=v)[0] for v in ("beside", "facing")]
    expected = [observe(pose[:1], "right", np.concatenate([target[:1], near[0]]), "bayes", v)[0, 0]
                for v in ("beside", "facing")]
    assert views == pytest.approx(expected, rel=1e-9) and abs(views[0] - views[1]) > 1e-3
