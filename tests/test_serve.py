"""`deixis serve`, server side (no browser): the live session follows a new target in place, the server's drag
callback turns the character toward the dragged target within 2 s of simulated time, the page is served on
127.0.0.1, and bad or busy ports (and a missing viser) are refused in one line before anything heavy loads."""

import socket
import sys
import time
import urllib.request

import numpy as np
import pytest

from deixis.cli import main
from deixis.errors import DeixisError
from deixis.rl.policy import load_policy
from deixis.outputs.live import Goal, LiveSession
from screen_checks import free_port

FIRST, SECOND = np.array([2.0, -0.9, 1.45]), np.array([1.5, 0.8, 1.2])


def test_live_session_follows_a_new_target_in_place():
    session = LiveSession(load_policy("amp-fr"), [Goal(FIRST, "right", "first")], follow=True)
    try:
        for _ in range(60):
            session.step()
        assert np.degrees(session.angle) < 10 and session.ended_for == -1
        before = session.qpos
        session.set_target(SECOND)  # no hand: the target's side (left)
        session.step()
        assert session.hand == "left" and np.allclose(session.target, SECOND)
        start_angle = np.degrees(session.env.evaluate_rewards()["pointing_angle"][0])
        assert start_angle > 45  # the left forearm hangs, far from the new target
        assert np.abs(session.qpos[:3] - before[:3]).max() < 0.05  # no restart from rest: the body stays put
        for _ in range(59):  # 2 s of simulated time in all
            session.step()
        assert np.degrees(session.angle) < 0.3 * start_angle
        for _ in range(150):  # the episode does not end while it follows (5 s more)
            session.step()
        assert session.ended_for == -1 and not session.fell
    finally:
        session.close()


def test_set_target_refuses_bad_goals():
    session = LiveSession(load_policy("amp-fr"), [Goal(FIRST, "right", "first")], follow=True)
    try:
        with pytest.raises(DeixisError):
            session.set_target([1.0, np.nan, 1.0])
        with pytest.raises(DeixisError):
            session.set_target(FIRST, hand="both")
    finally:
        session.close()


def ray_angle(viewer) -> float:
    """Degrees between the drawn pointing ray and the line from its start to the target."""
    start, end = viewer.character.ray(viewer.session.hand, viewer.session.target, viewer.session.rule)
    to_target = viewer.session.target - start
    cos = np.dot(end - start, to_target) / (np.linalg.norm(end - start) * np.linalg.norm(to_target))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


@pytest.mark.slow
def test_dragging_the_target_turns_the_character_toward_it():
    pytest.importorskip("viser")
    from deixis.outputs.serve import BrowserViewer

    port = free_port()
    viewer = BrowserViewer("amp-fr", host="127.0.0.1", port=port, target=FIRST)
    try:
        url = viewer.start()
        assert url == f"http://127.0.0.1:{port}"
        assert viewer.server.get_host() == "127.0.0.1"
        page = urllib.request.urlopen(url, timeout=10).read()
        assert b"<html" in page.lower()
        time.sleep(2.0)  # the thread steps in real time: about 60 control steps toward the first target
        assert np.degrees(viewer.session.angle) < 10 and ray_angle(viewer) < 10
        viewer.gizmo.position = tuple(SECOND)  # as the page's gizmo sets it, then its drag callback runs
        viewer.on_drag(viewer.gizmo.position)
        deadline = viewer.steps + 2
        while viewer.steps < deadline:  # the new goal is applied at the next step
            time.sleep(0.01)
        assert np.allclose(viewer.session.target, SECOND) and viewer.session.hand == "left"
        start_angle, start_step = ray_angle(viewer), viewer.session.steps
        assert start_angle > 45
        while viewer.session.steps < start_step + 60:  # 2 s of simulated time
            time.sleep(0.05)
        assert np.degrees(viewer.session.angle) < 0.3 * start_angle
        assert ray_angle(viewer) < 0.3 * start_angle
        stats = viewer.stats()
        assert stats["steps"] >= 100 and 0.8 < stats["realtime_factor"] < 1.1
    finally:
        viewer.stop()
    assert viewer._thread is not None and not viewer._thread.is_alive()


def test_hand_and_policy_pickers():
    pytest.importorskip("viser")
    from deixis.outputs.serve import BrowserViewer

    viewer = BrowserViewer("amp-fr", host="127.0.0.1", port=free_port(), target=FIRST)
    try:
        viewer.start()
        assert "amp-fr" in viewer.policy_picker.options and "dm32" in viewer.policy_picker.options
        viewer.set_hand("left")
        viewer.set_policy("dm32")
        assert viewer.session.policy.name == "dm32" and viewer.session.hand == "left"
        steps = viewer.steps
        time.sleep(0.5)
        assert viewer.steps > steps  # the new session runs
        assert "dm32" in viewer.readout_text() and "left hand" in viewer.readout_text()
    finally:
        viewer.stop()


def test_readout_names_the_rule_of_the_policy(eye_rule_policy):
    from deixis.outputs.serve import BrowserViewer

    for policy, label in (("amp-fr", "forearm-target angle **"),
                          (str(eye_rule_policy), "eye-fingertip-target angle **")):
        viewer = BrowserViewer(policy, port=free_port(), target=FIRST)  # not started: no server, no thread
        try:
            assert label in viewer.readout_text()
        finally:
            viewer.session.close()


@pytest.mark.slow
def test_serve_runs_for_seconds_and_prints_its_url(capsys):
    pytest.importorskip("viser")
    port = free_port()
    assert main(["serve", "amp-fr", "--port", str(port), "--seconds", "1.5"]) == 0
    out = capsys.readouterr().out
    assert f"http://127.0.0.1:{port}" in out and "real-time factor" in out
    with socket.socket() as s:  # it has let the port go
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


@pytest.fixture
def no_heavy_work(monkeypatch):
    """Loading a policy would mean the port was not checked first."""
    import deixis.rl.policy

    def refuse(*args, **kwargs):
        raise AssertionError("a policy was loaded before the port was checked")

    monkeypatch.setattr(deixis.rl.policy, "load_policy", refuse)


@pytest.mark.parametrize("port", ["0", "65536", "-1", "abc", "80.5", ""])
def test_bad_ports_are_refused_in_one_line(port, capsys, no_heavy_work):
    assert main(["serve", "--port", port]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "port number from 1 to 65535" in err


def test_a_port_in_use_is_refused_in_one_line(capsys, no_heavy_work):
    pytest.importorskip("viser")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["serve", "--port", str(port), "--seconds", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"port {port}" in err and "already in use" in err


def test_without_viser_it_says_how_to_install(capsys, monkeypatch, no_heavy_work):
    monkeypatch.setitem(sys.modules, "viser", None)
    assert main(["serve", "--port", str(free_port())]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "pip install 'deixis[serve]'" in err


def test_capsule_mesh_is_closed_and_faces_outward():
    from deixis.outputs.serve import capsule_mesh

    vertices, faces = capsule_mesh(0.05, 0.1)
    assert np.allclose(np.abs(vertices[:, 2]).max(), 0.15, atol=1e-6)
    assert np.linalg.norm(vertices[:, :2], axis=1).max() <= 0.05 + 1e-6
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centres = tri.mean(1)
    centres[:, 2] -= np.clip(centres[:, 2], -0.1, 0.1)  # from the capsule's axis
    keep = np.linalg.norm(normals, axis=1) > 1e-12  # the poles' degenerate triangles aside
    assert (np.einsum("ij,ij->i", normals[keep], centres[keep]) > 0).all()


def test_a_context_policys_distractors_appear_around_the_target_and_follow_it():
    pytest.importorskip("viser")
    from deixis.context import angles_at
    from deixis.outputs.serve import BrowserViewer

    viewer = BrowserViewer("context", host="127.0.0.1", port=free_port(), target=FIRST, policy_names=["context",
                                                                                                       "amp-fr"])
    try:
        viewer.start()
        deadline = viewer.steps + 3
        while viewer.steps < deadline:
            time.sleep(0.01)

        def shown():
            return np.array([s.position for s in viewer.distractors if s.visible])

        objects = viewer.distractor_positions()
        assert objects.shape == (4, 3) and np.allclose(shown(), objects)
        eye = viewer.session.env.physics.site_pos[0, viewer.session.env.physics.model.site("eye").id]
        # One separation per episode, measured from the eye at reset (the eye has moved a little since).
        separation = np.degrees(angles_at(eye, FIRST, objects))
        assert np.min(np.abs(np.median(separation) - np.array([5.0, 10.0, 20.0, 40.0]))) < 2.0
        assert np.ptp(separation) < 2.0
        viewer.on_drag(tuple(SECOND))  # a new target: the env redraws the scene around it
        deadline = viewer.steps + 3
        while viewer.steps < deadline:
            time.sleep(0.01)
        moved = shown()
        assert len(moved) == 4 and np.linalg.norm(moved.mean(axis=0) - SECOND) < np.linalg.norm(moved.mean(axis=0)
                                                                                                - FIRST)
        viewer.set_policy("amp-fr")  # blind to distractors: none shown
        deadline = viewer.steps + 3
        while viewer.steps < deadline:
            time.sleep(0.01)
        assert len(shown()) == 0 and viewer.distractor_positions().shape == (0, 3)
    finally:
        viewer.stop()
