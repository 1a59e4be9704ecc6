"""The constants and formulas the README's published numbers rest on, pinned: each test names the numbers that
move if it fails. They run first (``conftest.py`` moves every ``pinned`` test to the front; ``pytest -m pinned``
runs them alone, in seconds), so that a changed formula fails the suite within its first minute, long before
the end-to-end checks of the tables (``tests/test_readme_tables.py``) that would also catch it.

Expected values are worked out by hand (closed forms), not recorded from the code; where a number is a
convention (a threshold, a literature default), the test says where it comes from."""

import dataclasses

import numpy as np
import pytest
import torch
from test_observer import pose_with

from deixis import transforms as tf
from deixis.analysis.segment import SegmentationConfig
from deixis.evaluation import metrics as em
from deixis.observer import (ANGULAR_SD_DEG, VERTICAL_BIAS_DEG, VIEWPOINTS, arm_direction, observe, reading_ray)
from deixis.body import humanoid
from deixis.pointing import (angle_label, eye_ray_angle, pointing_angle, pointing_reward, pose_pointing_angle, quadrant,
                             rule_label, rule_points, theta_hat)
from deixis.rl.amp import style_reward
from deixis.rl.ppo import compute_gae
from deixis.sim import rewards as rw
from deixis.sim.config import SimConfig
from deixis.sim.reward_terms import reward_terms, total, weighted_terms

pytestmark = pytest.mark.pinned


def elevation_deg(d):
    d = np.asarray(d, float)
    return np.degrees(np.arctan2(d[..., 2], np.linalg.norm(d[..., :2], axis=-1)))


# ----- the segmenter: Tables I-II ------------------------------------------------------------------------------

def test_segmenter_thresholds_and_walk_rules():
    """Moves Tables I-II: the number of movements found (122 on the default dataset), their phase boundaries,
    so Table II's rise, hold and return times, and Table I's peak speeds and apex angles. ``onset_fraction``
    (movement onset and end at 5% of the peak speed, the README's stated method) is where the boundary walks
    start: measured, 0.08 or 0.15 moves none of the default dataset's 122 movements, as each walk goes on to
    the speed's foot; besides this pin, 0.08 moves the frames of a hand-built take that starts on a hold
    (tests/test_analysis_segment_frames.py)."""
    assert dataclasses.asdict(SegmentationConfig()) == {
        "cutoff_hz": 10.0, "plane": "3d", "min_peak": 0.15, "min_prominence": 0.10, "rest_radius": 0.05,
        "onset_fraction": 0.05, "split_fraction": 0.5, "min_correction": 0.018, "min_duration": 0.3,
        "min_track": 0.5, "min_rest": 0.25, "min_arm_peak": 0.06, "censored": True}


# ----- the observer: Table V -----------------------------------------------------------------------------------

def test_observer_bias_and_spread_are_the_literature_defaults():
    """Moves Table V (every arm and bayes accuracy and legibility, and the reading errors): Bangerter &
    Oppenheimer (2006) report a ~3 degree vertical bias and ~3 degree detection error (``deixis.observer``)."""
    assert VERTICAL_BIAS_DEG == 3.0
    assert ANGULAR_SD_DEG == 3.0
    assert {k: (v.offset, v.eye_weight, v.arm_bias) for k, v in VIEWPOINTS.items()} == {
        "facing": ((2.0, 0.0, 1.6), 0.5, True), "beside": ((0.0, 1.0, 1.6), 0.0, True),
        "behind": ((-0.3, 0.2, 1.6), 1.0, False)}


def test_the_arm_reading_is_tilted_up_by_the_bias():
    """Moves Table V's arm rows: a horizontal shoulder -> fingertip line is read 3 degrees high, whatever its
    heading; a line already at 10 degrees is read at 13."""
    shoulder = np.zeros(3)
    for heading in (0.0, 70.0, -135.0):
        h = np.radians(heading)
        pose = pose_with(shoulder, [0.6 * np.cos(h), 0.6 * np.sin(h), 0.0])
        d = arm_direction(pose, "right")
        assert elevation_deg(d) == pytest.approx(VERTICAL_BIAS_DEG, abs=1e-12)
        assert np.degrees(np.arctan2(d[1], d[0])) == pytest.approx(heading, abs=1e-9)
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-12)
    up10 = [np.cos(np.radians(10)), 0.0, np.sin(np.radians(10))]
    assert elevation_deg(arm_direction(pose_with(shoulder, up10), "right")) == pytest.approx(13.0, abs=1e-12)


def test_the_bayes_reading_mixes_the_lines_and_its_posterior_is_a_von_mises_softmax():
    """Moves Table V's bayes rows (accuracy and legibility): from the facing viewpoint the read direction is the
    normalised half-and-half mix of the biased arm line and the eye line; the posterior over K objects is the
    softmax of cos(angle) / sd^2 (sd 3 degrees)."""
    shoulder, tip, eye = np.zeros(3), np.array([0.6, 0.0, 0.0]), np.array([0.0, 0.0, 0.6])
    pose = pose_with(shoulder, tip, eye)
    origin, direction = reading_ray(pose, "right", "bayes", "facing")
    np.testing.assert_array_equal(origin, tip)
    arm = np.array([np.cos(np.radians(3.0)), 0.0, np.sin(np.radians(3.0))])
    eye_line = np.array([1.0, 0.0, -1.0]) / np.sqrt(2.0)
    mix = (arm + eye_line) / np.linalg.norm(arm + eye_line)
    np.testing.assert_allclose(direction, mix, atol=1e-12)
    # behind the shoulder: the eye line alone, no bias
    np.testing.assert_allclose(reading_ray(pose, "right", "bayes", "behind")[1], eye_line, atol=1e-12)
    # two objects 2 and 4 degrees off the read ray, seen from the fingertip: p = softmax(kappa cos a)
    axis = np.cross(mix, [0.0, 1.0, 0.0])
    objects = np.array([tip + 3.0 * tf.quat_rotate(tf.quat_from_axis_angle(axis, np.radians(a)), mix)
                        for a in (2.0, 4.0)])
    kappa = 1.0 / np.radians(3.0) ** 2
    logits = kappa * np.cos(np.radians([2.0, 4.0]))
    expected = np.exp(logits - logits.max()) / np.exp(logits - logits.max()).sum()
    np.testing.assert_allclose(observe(pose, "right", objects, "bayes", "facing")[0], expected, rtol=1e-9)
    np.testing.assert_array_equal(observe(pose, "right", objects, "arm"), [[1.0, 0.0]])


# ----- the pointing reward and the reward scales: Tables III-IV, the training table ----------------------------

def test_the_pointing_reward_is_the_papers():
    """Moves every r column: Tables III-IV (r_max, r_mean, vel_r, acc_r, jerk_r), Table V's rows are selected
    by it, and the training table's r_G and held-out r columns. theta_hat = 1 - angle / pi,
    r_pt = (e^theta_hat - 1) / e (max 0.632); "normalised" divides by e - 1 instead."""
    angles = np.radians([0.0, 17.0, 90.0, 180.0])
    th = 1.0 - angles / np.pi
    np.testing.assert_allclose(theta_hat(angles), th, rtol=1e-15)
    np.testing.assert_allclose(pointing_reward(angles), (np.exp(th) - 1.0) / np.e, rtol=1e-15)
    np.testing.assert_allclose(pointing_reward(angles, "normalised"), (np.exp(th) - 1.0) / (np.e - 1.0), rtol=1e-15)
    assert pointing_reward(0.0) == pytest.approx(0.632, abs=5e-4)  # the README's "max 0.632"
    assert pointing_reward(np.radians(17.0)) == pytest.approx(0.542, abs=5e-4)  # sim/config.py's 17-degree note
    # the angle is at the tip, between origin -> tip extended and tip -> target
    origin, tip = np.array([0.0, 0.0, 1.0]), np.array([0.3, 0.0, 1.0])
    target = tip + np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    assert pointing_angle(origin, tip, target) == pytest.approx(np.radians(30.0), abs=1e-12)


def test_the_pointing_rules_rays_and_their_names():
    """Moves every r column and angle of Tables III-V: the forearm rule's ray is elbow -> wrist (the paper's), the
    eye-fingertip rule's eye -> fingertip; each hand uses its own points."""
    h = humanoid()
    pose = pose_with(np.zeros(3), [0.0, 0.0, 0.0], eye=[0.0, 0.0, 1.5], hand="left")
    body = pose.body_pos.copy()
    for hand, y in (("left", 0.2), ("right", -0.2)):
        elbow, wrist = h.hand_bodies(hand)
        body[elbow], body[wrist] = [0.0, y, 1.2], [0.3, y, 1.2]
    sites = pose.site_pos.copy()
    sites[h.site("left_fingertip")] = [0.5, 0.2, 1.5]
    pose = type(pose)(body, pose.body_rot, sites, pose.site_rot)
    np.testing.assert_array_equal(np.array(rule_points(pose, "left")), [[0.0, 0.2, 1.2], [0.3, 0.2, 1.2]])
    np.testing.assert_array_equal(np.array(rule_points(pose, "right", "forearm")), [[0.0, -0.2, 1.2], [0.3, -0.2, 1.2]])
    np.testing.assert_array_equal(np.array(rule_points(pose, "left", "eye_fingertip")),
                                  [[0.0, 0.0, 1.5], [0.5, 0.2, 1.5]])
    target = np.array([1.3, 1.2, 1.2])  # 45 degrees to the left of the left forearm, seen from the wrist
    assert pose_pointing_angle(pose, "left", target) == pytest.approx(np.pi / 4, abs=1e-12)
    assert pose_pointing_angle(pose, "left", target, "eye_fingertip") == pytest.approx(
        pointing_angle([0.0, 0.0, 1.5], [0.5, 0.2, 1.5], target), abs=1e-15)
    # the eye ray's angle is at the eye: 0 with the fingertip on the eye -> target line
    assert eye_ray_angle(pose, "left", [1.0, 0.4, 1.5]) == pytest.approx(0.0, abs=1e-12)
    assert eye_ray_angle(pose, "left", [0.0, 0.0, 2.5]) == pytest.approx(np.pi / 2, abs=1e-12)
    assert [rule_label(r) for r in ("forearm", "eye_fingertip")] == ["forearm", "eye-fingertip"]
    assert angle_label("eye_fingertip") == "eye-fingertip-target angle"
    with pytest.raises(ValueError, match="unknown pointing rule 'wrist'; choose one of"):
        rule_points(pose, "left", "wrist")
    with pytest.raises(ValueError, match="unknown pointing rule 'wrist'; choose one of"):
        rule_label("wrist")
    with pytest.raises(ValueError, match="unknown pointing reward variant 'max'; choose one of"):
        pointing_reward(0.0, "max")


def test_quadrants_split_at_the_body_axes_and_the_shoulder_height():
    """Moves Tables I-II's and Table IV's per-quadrant rows: front/back at x = 0, left/right at y = 0 (left is
    +y), top/bottom at the shoulder height, 1.37 m; a target on a boundary counts as front, left, top."""
    assert quadrant([1.0, 1.0, 2.0]) == "front_left_top"
    assert quadrant([-1.0, -1.0, 0.5]) == "back_right_bottom"
    assert quadrant([0.0, 0.0, 1.37]) == "front_left_top"
    assert quadrant([-1e-9, -1e-9, 1.37 - 1e-9]) == "back_right_bottom"
    assert quadrant([1.0, 0.0, 1.5], shoulder_height=1.6) == "front_left_bottom"


def test_reward_scales_and_weights_are_deepmimics():
    """Moves the training table's r_I (clips) of a new run and what any retraining learns (the bundled policies
    carry these in their files, so their rows move only if retrained): r = 0.7 r_I + 0.3 r_G, r_I's weights
    0.65 / 0.1 / 0.15 / 0.1 and scales 2 / 0.1 / 40 / 10 (the DeepMimic paper's)."""
    c = SimConfig()
    got = {"tracking_weight": c.tracking_weight, **{k: getattr(c.reward, k) for k in ("w_task", "pose_weight", "velocity_weight",
                                      "end_effector_weight", "com_weight", "pose_scale", "velocity_scale",
                                      "end_effector_scale", "com_scale", "pointing_variant", "pointing_rule",
                                      "w_precision", "precision_sd_deg")}}
    assert got == {"tracking_weight": 0.7, "w_task": 0.3, "pose_weight": 0.65, "velocity_weight": 0.1,
                   "end_effector_weight": 0.15, "com_weight": 0.1, "pose_scale": 2.0, "velocity_scale": 0.1,
                   "end_effector_scale": 40.0, "com_scale": 10.0, "pointing_variant": "paper",
                   "pointing_rule": "forearm", "w_precision": 0.0, "precision_sd_deg": 10.0}


def test_the_imitation_terms_are_gaussians_of_their_errors():
    """Moves r_I (clips) in the training table (its standing-still row is simulated now): each term is
    exp(-scale * squared error), the pose term over the angles of the joints' relative rotations."""
    base = tf.axis_angle_to_mat(np.array([0.3, -0.4, 0.5]), 0.9)  # neither pose is the identity
    ref = np.stack([base, base.T])[None]
    sim = ref.copy()
    sim[0, 1] = ref[0, 1] @ tf.axis_angle_to_mat(np.array([0.0, 0.0, 1.0]), 0.2)
    assert rw.rotation_angle(ref, sim)[0, 1] == pytest.approx(0.2, abs=1e-12)
    assert rw.pose_reward(sim, ref, 2.0)[0] == pytest.approx(np.exp(-2.0 * 0.04), rel=1e-12)
    assert rw.velocity_reward(np.array([[2.0, 3.0]]), np.array([[1.0, 1.0]]), 0.1)[0] == pytest.approx(np.exp(-0.5))
    ee = np.full((1, 4, 3), 0.5)
    ee_sim = ee.copy()
    ee_sim[0, 2] += [0.0, 0.1, 0.0]
    assert rw.end_effector_reward(ee_sim, ee, 40.0)[0] == pytest.approx(np.exp(-0.4), rel=1e-12)
    com = np.array([[0.1, 0.0, 0.9]])
    assert rw.com_reward(com + [0.1, 0.0, 0.2], com, 10.0)[0] == pytest.approx(np.exp(-0.5))
    terms = reward_terms(SimConfig())  # paper eq. 1: r = w_I r_I + w_G r_G
    shares = weighted_terms(terms, {"reward_imitation": np.array([0.5]), "reward_pointing": np.array([0.2])},
                            {"onset": 1.0})
    assert total(shares, 1)[0] == pytest.approx(0.41)
    assert rw.precision_reward(np.radians(10.0), 10.0) == pytest.approx(np.exp(-0.5), rel=1e-12)


# ----- the evaluation's smoothness metrics: Tables III-IV ------------------------------------------------------

def test_curve_metrics_are_mean_absolute_finite_differences():
    """Moves Tables III-IV's vel_r, acc_r and jerk_r (and r_max, r_mean): on r = t^3 sampled at dt, the first,
    second and third differences divided by dt, dt^2, dt^3 average to known values."""
    dt = 0.1
    t = np.arange(6) * dt
    m = em.curve_metrics(t**3, dt)
    d1 = np.diff(t**3)
    assert m["vel_r"] == pytest.approx(np.mean(np.abs(d1)) / dt, rel=1e-12)
    assert m["acc_r"] == pytest.approx(np.mean(np.abs(np.diff(d1))) / dt**2, rel=1e-12)
    assert m["jerk_r"] == pytest.approx(6.0, rel=1e-9)  # the third difference of t^3 is 6 dt^3 exactly
    assert (m["r_max"], m["r_min"]) == (pytest.approx(0.125), 0.0)
    assert m["r_mean"] == pytest.approx(np.mean(t**3), rel=1e-12)
    s = em.summarize([{"r_max": 1.0}, {"r_max": 2.0}, {"r_max": 6.0}])
    assert s["r_max"] == {"mean": 3.0, "sd": pytest.approx(np.sqrt(7.0)), "n": 3}  # sample sd (ddof 1)
    # a metric only some episodes have is summarised over those; one value has sd 0; none, no entry
    s = em.summarize([{"r_min": 0.5, "jerk_r": 2.0}, {"r_min": 0.7}])
    assert "r_max" not in s and s["jerk_r"] == {"mean": 2.0, "sd": 0.0, "n": 1}
    assert s["r_min"] == {"mean": pytest.approx(0.6), "sd": pytest.approx(np.sqrt(0.02)), "n": 2}
    assert em.curve_metrics(np.array([0.0, 1.0, 0.0, 1.0]), 1.0)["jerk_r"] == 4.0  # 4 samples: the fewest
    with pytest.raises(ValueError, match=r"a reward curve needs at least 4 samples to take a third derivative, "
                                         r"got shape \(3,\)"):
        em.curve_metrics(np.zeros(3), 0.1)


# ----- learning: what any retraining learns --------------------------------------------------------------------

def test_gae_and_the_amp_style_reward():
    """Move what a retraining learns (the training table's rows once retrained, and the time-to-skill numbers):
    GAE's recursion A_t = delta_t + gamma lambda (1 - done_t) A_{t+1}, and AMP's style reward
    max(0, 1 - (D - 1)^2 / 4)."""
    rewards = torch.tensor([[1.0], [0.0], [2.0]])
    values = torch.tensor([[0.5], [0.2], [0.1]])
    next_values = torch.tensor([[0.2], [0.1], [0.3]])
    dones = torch.tensor([[False], [True], [False]])
    gamma, lam = 0.9, 0.8
    deltas = rewards + gamma * next_values - values
    a2 = deltas[2]
    a1 = deltas[1]  # done at t = 1: nothing flows back from t = 2
    a0 = deltas[0] + gamma * lam * a1
    adv, targets = compute_gae(rewards, values, next_values, dones, gamma, lam)
    torch.testing.assert_close(adv, torch.stack([a0, a1, a2]))
    torch.testing.assert_close(targets, adv + values)
    d = torch.tensor([1.0, 0.0, -1.0, -3.0, 2.0])
    torch.testing.assert_close(style_reward(d), torch.tensor([1.0, 0.75, 0.0, 0.0, 0.75]))
