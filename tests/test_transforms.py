"""Rotation and frame conventions (deixis.transforms) against closed forms and each other: every pointing angle,
reward and mocap retarget goes through them."""

import numpy as np
import pytest

from deixis import transforms as tf

RNG = np.random.default_rng(7)
X, Y, Z = np.eye(3)


def random_quats(n: int) -> np.ndarray:
    return tf.quat_canonical(RNG.normal(size=(n, 4)))


def test_normalize_gives_unit_vectors_and_leaves_zero_alone():
    v = np.array([[3.0, 0.0, 4.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(tf.normalize(v), [[0.6, 0.0, 0.8], [0.0, 0.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(tf.normalize(np.array([[3.0, 0.0], [4.0, 2.0]]), axis=0), [[0.6, 0.0], [0.8, 1.0]])


def test_quaternion_product_composes_rotations_and_the_basis_multiplies_as_hamilton_did():
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_array_equal(tf.quat_mul(i, j), k)
    np.testing.assert_array_equal(tf.quat_mul(j, k), i)
    np.testing.assert_array_equal(tf.quat_mul(k, i), j)
    np.testing.assert_array_equal(tf.quat_mul(j, i), -k)
    a, b = random_quats(5), random_quats(5)
    np.testing.assert_allclose(tf.quat_to_mat(tf.quat_mul(a, b)), tf.quat_to_mat(a) @ tf.quat_to_mat(b), atol=1e-12)
    np.testing.assert_allclose(tf.quat_mul(a, tf.quat_conj(a)), np.tile([1.0, 0, 0, 0], (5, 1)), atol=1e-12)
    np.testing.assert_array_equal(tf.quat_conj([1.0, 2.0, 3.0, 4.0]), [1.0, -2.0, -3.0, -4.0])


def test_canonical_quaternions_have_non_negative_w_and_unit_length():
    q = tf.quat_canonical(np.array([[-2.0, 0.0, 0.0, 0.0], [0.0, 3.0, 0.0, 4.0], [1.0, 1.0, 1.0, 1.0]]))
    np.testing.assert_allclose(q, [[1.0, 0, 0, 0], [0.0, 0.6, 0.0, 0.8], [0.5, 0.5, 0.5, 0.5]], atol=1e-15)


def test_axis_angle_quaternions_matrices_and_rotating_vectors_agree():
    q = tf.quat_from_axis_angle(np.array([0.0, 0.0, 2.0]), np.pi / 2)  # the axis need not be unit
    np.testing.assert_allclose(q, [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], atol=1e-15)
    np.testing.assert_allclose(tf.quat_rotate(q, X), Y, atol=1e-15)
    np.testing.assert_allclose(tf.quat_to_mat(q), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    axis = np.array([0.2, -0.5, 0.8])
    angles = np.array([0.3, 1.7, -2.5])
    mats = tf.axis_angle_to_mat(axis, angles)
    np.testing.assert_allclose(mats, tf.quat_to_mat(tf.quat_from_axis_angle(axis, angles)), atol=1e-12)
    np.testing.assert_allclose(mats @ mats.swapaxes(-1, -2), np.broadcast_to(np.eye(3), (3, 3, 3)), atol=1e-12)
    qs, v = random_quats(6), RNG.normal(size=(6, 3))
    np.testing.assert_allclose(tf.quat_rotate(qs, v), np.einsum("nij,nj->ni", tf.quat_to_mat(qs), v), atol=1e-12)


def test_rotation_vectors_round_trip_and_stay_in_zero_to_pi():
    axis = tf.normalize(np.array([1.0, -2.0, 0.5]))
    for angle in (1e-12, 0.4, 2.0, np.pi - 1e-9):
        rv = tf.quat_to_axis_angle(tf.quat_from_axis_angle(axis, angle))
        np.testing.assert_allclose(rv, axis * angle, rtol=1e-9, atol=0)
    # a rotation of 3*pi/2 about +axis is pi/2 about -axis
    np.testing.assert_allclose(tf.quat_to_axis_angle(tf.quat_from_axis_angle(axis, 1.5 * np.pi)), -axis * np.pi / 2,
                               atol=1e-12)
    np.testing.assert_array_equal(tf.quat_to_axis_angle(np.array([1.0, 0.0, 0.0, 0.0])), np.zeros(3))


@pytest.mark.parametrize("axis", [X, Y, Z, np.array([1.0, 1.0, 0.0]), np.array([0.3, -0.4, 0.9])])
@pytest.mark.parametrize("angle", [0.0, 0.7, np.pi - 1e-3, np.pi])
def test_matrices_turn_back_into_the_same_quaternion_even_near_180_degrees(axis, angle):
    q = tf.quat_canonical(tf.quat_from_axis_angle(axis, angle))
    got = tf.mat_to_quat(tf.quat_to_mat(q))
    # q and -q are one rotation: at exactly pi, w = 0 and either sign is canonical
    assert min(np.abs(got - q).max(), np.abs(got + q).max()) < 1e-12
    assert got[0] >= 0


def test_slerp_runs_along_the_shorter_arc_at_constant_speed():
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = tf.quat_from_axis_angle(Z, 1.2)
    for t in (0.0, 0.25, 0.5, 1.0):
        np.testing.assert_allclose(tf.slerp(q0, q1, t), tf.quat_from_axis_angle(Z, 1.2 * t), atol=1e-12)
    # -q1 is the same rotation: slerp takes the short way to it too
    np.testing.assert_allclose(tf.slerp(q0, -q1, 0.5), tf.quat_from_axis_angle(Z, 0.6), atol=1e-12)
    # nearly equal ends: the linear blend, still unit
    q2 = tf.quat_from_axis_angle(Z, 1e-8)
    np.testing.assert_allclose(tf.slerp(q0, q2, 0.5), tf.quat_from_axis_angle(Z, 0.5e-8), atol=1e-15)


def test_heading_is_the_yaw_of_the_forward_axis_with_pitch_and_roll_ignored():
    yaw = 0.8
    q = tf.quat_mul(tf.quat_mul(tf.quat_from_axis_angle(Z, yaw), tf.quat_from_axis_angle(Y, -0.4)),
                    tf.quat_from_axis_angle(X, 0.6))  # yawed, pitched and rolled
    assert tf.heading_angle(q) == pytest.approx(yaw, abs=1e-12)
    forward = tf.quat_rotate(q, X)
    in_heading = tf.quat_rotate(tf.heading_quat_inv(q), forward)
    assert in_heading[1] == pytest.approx(0.0, abs=1e-12) and in_heading[0] > 0
    assert in_heading[2] == pytest.approx(forward[2], abs=1e-12)  # Z stays up
    np.testing.assert_allclose(tf.heading_mat_inv(tf.quat_to_mat(q)), tf.quat_to_mat(tf.heading_quat_inv(q)),
                               atol=1e-12)


def test_angle_between_is_exact_at_0_90_and_180_degrees():
    np.testing.assert_allclose(tf.angle_between(np.array([X, X, X, X]), np.array([X, Y, -X, X + Y])),
                               [0.0, np.pi / 2, np.pi, np.pi / 4], atol=1e-15)
    assert tf.angle_between(X, 2.0 * X + 1e-9 * Y) == pytest.approx(0.5e-9, rel=1e-6)


def test_angular_velocity_of_a_steady_spin():
    dt, rate = 0.01, 2.0
    axis = tf.normalize(np.array([0.0, 0.6, 0.8]))
    q = tf.quat_from_axis_angle(axis, rate * dt * np.arange(5))
    np.testing.assert_allclose(tf.quat_angular_velocity(q, dt), np.tile(rate * axis, (5, 1)), atol=1e-9)
    # speeding up: the inner frames average the two neighbouring intervals, the ends take their own
    angles = np.array([0.0, 0.01, 0.03, 0.06])
    w = tf.quat_angular_velocity(tf.quat_from_axis_angle(Z, angles), dt)
    np.testing.assert_allclose(w[:, 2], [1.0, 1.5, 2.5, 3.0], atol=1e-9)
    np.testing.assert_array_equal(tf.quat_angular_velocity(np.array([[1.0, 0, 0, 0]]), dt), np.zeros((1, 3)))


def test_euler_triples_round_trip_and_the_twin_is_the_same_rotation():
    angles = np.array([[0.3, -0.5, 1.1], [-2.0, 1.2, 0.4], [0.1, 0.2, -3.0]])
    q = tf.quat_from_euler_xyz(angles)
    expected = np.stack([tf.axis_angle_to_mat(X, a) @ tf.axis_angle_to_mat(Y, b) @ tf.axis_angle_to_mat(Z, c)
                         for a, b, c in angles])
    np.testing.assert_allclose(tf.quat_to_mat(q), expected, atol=1e-12)
    principal, twin = tf.euler_xyz_from_quat(q)
    np.testing.assert_allclose(principal, angles, atol=1e-12)
    np.testing.assert_allclose(tf.quat_to_mat(tf.quat_from_euler_xyz(twin)), expected, atol=1e-12)
    assert np.all(np.abs(twin) <= np.pi) and np.all(np.abs(principal[:, 1]) <= np.pi / 2)
    # gimbal lock: y = 90 degrees, x and z fold into z alone
    locked, _ = tf.euler_xyz_from_quat(tf.quat_from_euler_xyz(np.array([0.4, np.pi / 2, 0.3])))
    assert locked[0] == 0.0
    np.testing.assert_allclose(tf.quat_to_mat(tf.quat_from_euler_xyz(locked)),
                               tf.quat_to_mat(tf.quat_from_euler_xyz(np.array([0.4, np.pi / 2, 0.3]))), atol=1e-6)


def test_rotation_fit_recovers_a_rotation_never_a_reflection_and_honours_weights():
    r = tf.quat_to_mat(random_quats(1))[0]
    a = RNG.normal(size=(6, 3))
    np.testing.assert_allclose(tf.rotation_fit(a, a @ r.T), r, atol=1e-12)
    # two vectors determine it; a zero vector is harmless
    two = np.array([X, Y, np.zeros(3)])
    np.testing.assert_allclose(tf.rotation_fit(two, two @ r.T), r, atol=1e-12)
    # mirrored targets: the best proper rotation (det +1), not the mirror
    mirrored = a * np.array([1.0, 1.0, -1.0])
    fit = tf.rotation_fit(a, mirrored)
    assert np.linalg.det(fit) == pytest.approx(1.0)
    # a wrong pair with weight 0 does not count
    b = a @ r.T
    b[0] = [5.0, -5.0, 5.0]
    w = np.ones(6)
    w[0] = 0.0
    np.testing.assert_allclose(tf.rotation_fit(a, b, w), r, atol=1e-12)


def test_integer_inputs_give_float_results():
    np.testing.assert_array_equal(tf.quat_mul([1, 0, 0, 0], [0, 1, 0, 0]), [0.0, 1.0, 0.0, 0.0])
    assert tf.quat_mul([1, 0, 0, 0], [0, 1, 0, 0]).dtype == np.float64
    assert tf.quat_mul(np.array([1, 0, 0, 0]), [0.5, 0.5, 0.5, 0.5]).dtype == np.float64
    assert tf.quat_rotate([0, 0, 0, 1], [1, 0, 0]).dtype == np.float64
    assert tf.quat_rotate([0.0, 0.0, 0.0, 1.0], [1, 0, 0]).dtype == np.float64


def test_batches_are_converted_one_by_one():
    """Every function on a batch gives what it gives on each member alone (the axes of the reductions)."""
    qs = random_quats(7)
    mats = tf.quat_to_mat(qs)
    np.testing.assert_allclose(tf.mat_to_quat(mats), np.stack([tf.mat_to_quat(m) for m in mats]), atol=1e-12)
    np.testing.assert_allclose(tf.mat_to_quat(mats), qs, atol=1e-12)
    q1 = random_quats(7)
    t = np.linspace(0.0, 1.0, 7)
    np.testing.assert_allclose(tf.slerp(qs, q1, t), np.stack([tf.slerp(a, b, c) for a, b, c in zip(qs, q1, t)]),
                               atol=1e-12)
    np.testing.assert_allclose(tf.heading_mat_inv(mats), np.stack([tf.heading_mat_inv(m) for m in mats]), atol=1e-12)
    a = RNG.normal(size=(7, 5, 3))
    b = np.einsum("kij,knj->kni", mats, a)
    np.testing.assert_allclose(tf.rotation_fit(a, b), mats, atol=1e-10)


def test_half_turns_with_zero_components_turn_back_into_their_quaternion():
    axes = tf.normalize(np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 0, 1], [0, 1, 1], [1, -1, 0],
                                  [0, 1, -1], [1, 0, -1], [0.3, 1, 0], [1, 0.2, 0], [0, 0.4, 1], [1, 0, 0.3]], float))
    q = np.concatenate([np.zeros((len(axes), 1)), axes], axis=1)  # w = 0: a half turn about each axis
    got = tf.mat_to_quat(tf.quat_to_mat(q))
    assert np.minimum(np.abs(got - q).max(-1), np.abs(got + q).max(-1)).max() < 1e-12


def test_rounding_past_one_does_not_give_nan():
    q = tf.normalize(np.array([-0.8466057152828365, -0.07966788016829934, -0.4536694052326027, -0.2666380739426069]))
    assert np.sum(q * q) > 1.0  # this unit quaternion's dot with itself rounds above 1
    np.testing.assert_allclose(tf.slerp(q, q, 0.3), q, atol=1e-12)
    angles = np.array([-0.31630015636915454, -np.pi / 2, -0.5442589828573099])
    assert tf.quat_to_mat(tf.quat_from_euler_xyz(angles))[0, 2] < -1.0  # rounds below -1
    principal, _ = tf.euler_xyz_from_quat(tf.quat_from_euler_xyz(angles))
    assert np.all(np.isfinite(principal)) and principal[1] == pytest.approx(-np.pi / 2)


def test_two_frames_give_their_one_interval_and_euler_edge_cases():
    q = tf.quat_from_axis_angle(Z, np.array([0.0, 0.02]))
    np.testing.assert_allclose(tf.quat_angular_velocity(q, 0.01), [[0, 0, 2.0], [0, 0, 2.0]], atol=1e-9)
    # x at 90 degrees (cos a cos b = 0 but not locked): the principal triple comes back
    angles = np.array([np.pi / 2, 0.3, 0.2])
    principal, twin = tf.euler_xyz_from_quat(tf.quat_from_euler_xyz(angles))
    np.testing.assert_allclose(principal, angles, atol=1e-12)
    # the twin is wrapped to (-pi, pi]: x = 0 has twin x = pi, not -pi
    _, twin = tf.euler_xyz_from_quat(tf.quat_from_euler_xyz(np.array([0.0, 0.2, 0.0])))
    np.testing.assert_allclose(twin, [np.pi, np.pi - 0.2, np.pi], atol=1e-12)
