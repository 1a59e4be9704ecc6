"""The observers (deixis.observer) on hand-made poses whose right answer is known."""

import numpy as np
import pytest

from deixis.body import Pose, humanoid
from deixis.context import make_scene
from deixis.observer import (OBSERVERS, arm_direction, choice, legibility, object_angles, observe, raise_elevation,
                             reading_ray)

H = humanoid()
SHOULDER = np.array([0.0, -0.18, 1.37])
EYE = np.array([0.09, 0.0, 1.5])


def pose_with(shoulder, fingertip, eye=EYE, hand="right") -> Pose:
    """A Pose whose only meaningful points are the hand's shoulder, the eye and the hand's fingertip;
    leading axes of the inputs give N poses."""
    shoulder, fingertip, eye = np.broadcast_arrays(*(np.asarray(v, float) for v in (shoulder, fingertip, eye)))
    lead = shoulder.shape[:-1]
    body = np.zeros(lead + (len(H.body_names), 3))
    sites = np.zeros(lead + (len(H.site_names), 3))
    body[..., H.body(f"{hand}_shoulder"), :] = shoulder
    sites[..., H.site("eye"), :] = eye
    sites[..., H.site(f"{hand}_fingertip"), :] = fingertip
    rot = np.broadcast_to(np.eye(3), lead + (len(H.body_names), 3, 3))
    return Pose(body, rot, sites, np.broadcast_to(np.eye(3), lead + (len(H.site_names), 3, 3)))


def rotate_about(v, axis, degrees):
    """Rodrigues' rotation of v about the unit axis."""
    axis = axis / np.linalg.norm(axis)
    a = np.radians(degrees)
    return v * np.cos(a) + np.cross(axis, v) * np.sin(a) + axis * (axis @ v) * (1 - np.cos(a))


def arm_at(point, shoulder=SHOULDER, length=0.6):
    """A pose whose shoulder -> fingertip line passes exactly through ``point``."""
    d = (point - shoulder) / np.linalg.norm(point - shoulder)
    return pose_with(shoulder, shoulder + length * d)


def test_an_aligned_arm_picks_the_target_and_a_15_degree_offset_picks_the_distractor():
    scene = make_scene([2.0, -0.6, 1.2], 20.0, k=4, seed=1, eye=SHOULDER)  # separations seen from the shoulder
    target = scene.target
    p = observe(arm_at(target), "right", scene.objects, "arm", vertical_bias_deg=0.0)
    assert p.shape == (1, 5) and choice(p)[0] == scene.target_index and p.sum() == 1.0
    # turn the arm 15 degrees from the target toward one distractor (20 degrees away): it now points 5 degrees
    # from that distractor and 15 from the target
    distractor = scene.distractors[0]
    u, v = target - SHOULDER, distractor - SHOULDER
    axis = np.cross(u, v)
    aimed = SHOULDER + rotate_about(u / np.linalg.norm(u), axis, 15.0)
    picked = scene.objects[choice(observe(arm_at(aimed), "right", scene.objects, "arm", vertical_bias_deg=0.0))[0]]
    np.testing.assert_allclose(picked, distractor)


def test_the_vertical_bias_reads_the_arm_too_high():
    d = raise_elevation(np.array([[1.0, 0.0, 0.0]]), 3.0)[0]
    assert np.degrees(np.arctan2(d[2], d[0])) == pytest.approx(3.0)
    # an arm aimed exactly at the target, with an object 5 degrees straight above it (seen from the fingertip
    # region): with no bias the target wins; with a 10 degree upward bias the object above wins
    target = np.array([3.0, -0.18, 1.37])
    above = SHOULDER + rotate_about(target - SHOULDER, np.array([0.0, 1.0, 0.0]), -5.0)
    objects = np.stack([target, above])
    pose = arm_at(target)
    assert choice(observe(pose, "right", objects, "arm", vertical_bias_deg=0.0))[0] == 0
    assert choice(observe(pose, "right", objects, "arm", vertical_bias_deg=10.0))[0] == 1
    assert np.degrees(np.arcsin(arm_direction(pose, "right", 3.0)[2])) == pytest.approx(3.0)


def test_the_eye_observer_picks_the_object_on_the_eye_fingertip_line():
    scene = make_scene([2.0, -0.5, 1.4], 10.0, k=4, seed=2, eye=EYE)
    for index in range(len(scene.objects)):
        obj = scene.objects[index]
        tip = EYE + 0.65 * (obj - EYE) / np.linalg.norm(obj - EYE)
        pose = pose_with(SHOULDER, tip)  # the arm line misses it (the shoulder is below and beside the eye)
        assert choice(observe(pose, "right", scene.objects, "eye"))[0] == index


def test_bayes_posteriors_sum_to_one_legibility_falls_with_separation_and_is_uniform_when_spread_is_huge():
    target = np.array([2.0, -0.4, 1.3])
    pose = arm_at(target)
    legib = []
    for sep in (40.0, 20.0, 10.0, 5.0, 2.0):
        scene = make_scene(target, sep, k=4, seed=0, eye=SHOULDER)
        p = observe(pose, "right", scene.objects, "bayes", view="beside", vertical_bias_deg=0.0)
        np.testing.assert_allclose(p.sum(axis=1), 1.0)
        assert choice(p)[0] == scene.target_index
        legib.append(legibility(p, [scene.target_index])[0])
    assert all(a >= b for a, b in zip(legib, legib[1:])) and legib[2] > legib[3] > legib[4], legib
    assert legib[0] > 0.99 and legib[-1] < 0.6
    scene = make_scene(target, 10.0, k=4, seed=0)
    p = observe(pose, "right", scene.objects, "bayes", sd_deg=1e5)
    np.testing.assert_allclose(p, 1.0 / 5, atol=1e-6)


def test_bayes_mixes_the_readings_by_viewpoint_and_weight():
    # arm aimed at object 0, eye-fingertip line through object 1: the beside observer (arm) picks 0, the
    # behind-the-shoulder observer (eye) picks 1, an explicit weight moves between them
    objects = np.array([[2.5, -0.9, 1.0], [2.5, 0.3, 1.9]])
    tip = EYE + 0.65 * (objects[1] - EYE) / np.linalg.norm(objects[1] - EYE)
    shoulder = tip - 0.6 * (objects[0] - tip) / np.linalg.norm(objects[0] - tip)
    pose = pose_with(shoulder, tip)
    assert choice(observe(pose, "right", objects, "bayes", view="beside"))[0] == 0
    assert choice(observe(pose, "right", objects, "bayes", view="behind"))[0] == 1
    low = observe(pose, "right", objects, "bayes", eye_weight=0.3)[0, 1]
    high = observe(pose, "right", objects, "bayes", eye_weight=0.7)[0, 1]
    assert low < high
    with pytest.raises(ValueError):
        observe(pose, "right", objects, "bayes", eye_weight=1.5)
    with pytest.raises(ValueError):
        observe(pose, "right", objects, "nobody")


def test_observers_are_vectorised_over_poses():
    rng = np.random.default_rng(0)
    n = 6
    tips = SHOULDER + rng.normal([0.5, -0.1, 0.1], 0.1, size=(n, 3))
    poses = pose_with(np.broadcast_to(SHOULDER, (n, 3)), tips)
    objects = rng.uniform([1, -1, 0.8], [3, 1, 2], size=(n, 5, 3))
    for observer in OBSERVERS:
        together = observe(poses, "right", objects, observer)
        for i in range(n):
            alone = observe(pose_with(SHOULDER, tips[i]), "right", objects[i], observer)
            np.testing.assert_allclose(together[i], alone[0], atol=1e-12)


def test_a_real_pose_from_forward_kinematics_points_where_its_arm_does():
    q = H.rest_pose()
    q[H.joint("right_shoulder_y")] = -np.pi / 2  # right arm raised forward to horizontal
    q[H.joint("right_elbow")] = 0.0
    pose = H.fk(*H.standing_root(), q)
    sh = pose.body_pos[H.body("right_shoulder")]
    tip = pose.site_pos[H.site("right_fingertip")]
    ahead = sh + 3.0 * (tip - sh) / np.linalg.norm(tip - sh)
    scene = make_scene(ahead, 10.0, k=4, seed=5, eye=sh)
    assert choice(observe(pose, "right", scene.objects, "arm", vertical_bias_deg=0.0))[0] == scene.target_index


def test_bad_names_and_values_are_refused_with_what_to_choose():
    pose = pose_with(SHOULDER, SHOULDER + [0.6, 0.0, 0.0])
    objects = np.array([[2.0, 0.0, 1.4], [2.0, 1.0, 1.4]])
    with pytest.raises(ValueError, match=r"unknown viewpoint 'above'; choose one of \('facing', 'beside', 'behind'\)"):
        observe(pose, "right", objects, "bayes", view="above")
    with pytest.raises(ValueError, match=r"unknown observer 'nobody'; choose one of \('arm', 'eye', 'bayes'\)"):
        observe(pose, "right", objects, "nobody")
    with pytest.raises(ValueError, match=r"eye_weight must lie in \[0, 1\], got 1.5"):
        observe(pose, "right", objects, eye_weight=1.5)
    for sd in (0.0, -1.0):
        with pytest.raises(ValueError, match=f"sd_deg must be positive, got {sd}"):
            observe(pose, "right", objects, sd_deg=sd)
    # a spread under one degree is allowed (a careful observer: Cooney et al. 2018's 0.5 degrees)
    np.testing.assert_allclose(observe(pose, "right", objects, sd_deg=0.5).sum(axis=1), 1.0)


def test_the_default_observer_is_bayes_from_the_facing_viewpoint():
    pose = pose_with(SHOULDER, SHOULDER + [0.6, 0.0, 0.0])
    objects = np.array([[2.0, -0.18, 1.45], [2.0, -0.1, 1.37]])
    np.testing.assert_array_equal(observe(pose, "right", objects), observe(pose, "right", objects, "bayes", "facing"))
    assert 0.0 < observe(pose, "right", objects)[0, 0] < 1.0  # a posterior, not the arm's one-hot choice


def test_elevation_stops_at_straight_up_and_down_and_a_vertical_ray_keeps_heading_x():
    tilted = [[np.cos(np.radians(a)), 0.0, np.sin(np.radians(a))] for a in (-89.0, -70.0, 70.0, 89.0)]
    np.testing.assert_allclose(raise_elevation(np.array(tilted), 0.0), tilted, atol=1e-12)
    np.testing.assert_allclose(raise_elevation(np.array([0.0, 0.0, 2.0]), 3.0), [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(raise_elevation(np.array([0.0, 0.0, -1.0]), -3.0), [0.0, 0.0, -1.0], atol=1e-12)
    # a vertical ray has no heading of its own: lowering it tilts it toward +x
    s, c = np.sin(np.radians(3.0)), np.cos(np.radians(3.0))
    np.testing.assert_allclose(raise_elevation(np.array([0.0, 0.0, 1.0]), -3.0), [s, 0.0, c], atol=1e-12)


def test_the_arm_bias_applies_behind_the_shoulder_only_when_the_arm_line_is_read():
    """Behind the shoulder the arm cue carries no bias (``arm_bias`` False): with an explicit eye weight the
    arm part is the plain shoulder -> fingertip line."""
    pose = pose_with(np.zeros(3), [0.6, 0.0, 0.0], eye=[0.0, 0.0, 0.6])
    _, behind = reading_ray(pose, "right", "bayes", "behind", eye_weight=0.0)
    np.testing.assert_allclose(behind, [1.0, 0.0, 0.0], atol=1e-12)
    _, beside = reading_ray(pose, "right", "bayes", "beside", eye_weight=0.0)
    np.testing.assert_allclose(beside, raise_elevation(np.array([1.0, 0.0, 0.0]), 3.0), atol=1e-12)


def test_posteriors_stay_finite_for_a_pose_that_points_away_from_everything():
    """Each row is normalised on its own: a row far from every object (all near 180 degrees) beside a row on
    target must not underflow to 0 / 0 under a sharp spread."""
    poses = pose_with(np.zeros((2, 3)), np.array([[0.6, 0.0, 0.0], [-0.6, 0.0, 0.0]]))
    objects = np.array([[3.0, 0.0, 0.0], [3.0, 0.3, 0.0]])
    p = observe(poses, "right", objects, "bayes", view="beside", vertical_bias_deg=0.0, sd_deg=1.0)
    assert np.all(np.isfinite(p)) and np.allclose(p.sum(axis=1), 1.0)
    assert p[0, 0] > 0.99 and p[1, 1] > 0.5  # pointing away, the object a little off the line behind is nearer


def test_an_object_straight_behind_the_ray_is_at_180_degrees_not_nan():
    d = np.array([[1.0, 1.0, 1.0]]) / np.sqrt(3.0)  # rounding puts this cos just under -1
    angles = object_angles(np.zeros((1, 3)), d, -d[None] * 2.0)
    assert angles[0, 0] == pytest.approx(np.pi)


def test_legibility_takes_the_intended_index_of_each_row():
    p = np.array([[0.7, 0.3], [0.2, 0.8]])
    np.testing.assert_array_equal(legibility(p, np.array([1.0, 0.0])), [0.3, 0.2])  # indices read as integers
