"""What the viewers show, made without a display: ``LiveSession`` (a policy in the simulator, pointing at
targets picked from the keyboard or set from any thread) and ``ClipPlayback`` (a recording in a loop) make the
poses one control step at a time, and say in a status line what is going on. The MuJoCo window
(``outputs.viewer``) and the browser viewer (``outputs.serve``) are thin shells over them."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from deixis.errors import DeixisError
from deixis.motion.clip import MotionClip
from deixis.pointing import angle_label

KEY_HELP = "Up/Down: next/previous target   Enter: random target   Left/Right: that hand   Space: pause   Backspace: restart"
#: The keys as the window shows them, bottom left: (keys, what they do), one per line.
KEY_TABLE = (("Up / Down", "next / previous target"), ("Enter", "random target"), ("Left / Right", "that hand"),
             ("Space", "pause"), ("Backspace", "restart"), ("Tab / Shift+Tab", "MuJoCo's panels"))
#: ``--clip`` mode's keys: a recording has no targets or hands to pick.
CLIP_KEY_HELP = "Space: pause   Backspace: from the start"
CLIP_KEY_TABLE = (("Space", "pause"), ("Backspace", "from the start"), ("Tab / Shift+Tab", "MuJoCo's panels"))
# GLFW key codes, as MuJoCo's viewer passes them to key_callback. Letters are avoided: MuJoCo's viewer already
# binds most of them to its rendering flags.
KEY_SPACE, KEY_ENTER, KEY_BACKSPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 32, 257, 259, 262, 263, 264, 265
KEY_DELETE = 261
#: The key that withdraws the target, listed only for a policy that sees withdrawals (it then retracts).
WITHDRAW_KEY = ("Delete", "withdraw the target (retract)")
#: Random targets (Enter) are drawn from this box in the character's frame (m): in front, at pointing heights.
RANDOM_TARGET_BOX = ((1.0, 2.5), (-1.5, 1.5), (0.5, 2.0))


@dataclass
class Goal:
    """A target to point at, the hand to point with, and a label for the status line."""

    target: np.ndarray
    hand: str
    label: str


class LiveSession:
    """One humanoid driven by ``policy`` from the rest pose toward the current goal. An episode lasts
    ``episode_s``; it then holds ``hold_s`` and starts again. Keys (``handle_key``) change goal, hand or pause;
    ``set_target`` (any thread) gives a new goal. For a policy that sees the target's withdrawal
    (``sim.observation.observe_withdrawal``), ``withdraw`` (any thread; the Delete key) withdraws the target of the running
    episode: the character retracts to rest; a new target (or a restart) makes one stand again.

    With ``follow=True`` (the browser viewer) a new target changes the goal of the running episode in place, so
    the character turns from where it is toward it, and the episode does not end (unless the character falls:
    it then holds and starts again from rest). A policy that observes its episode phase (DeepMimic) still
    runs episodes of ``episode_s``, each new one from rest."""

    key_help, key_table = KEY_HELP, KEY_TABLE

    def __init__(self, policy, goals: list[Goal], episode_s: float = 3.0, hold_s: float = 1.0, seed: int = 0,
                 follow: bool = False):
        from deixis.evaluation.protocol import policy_env, policy_rule

        if not goals:
            raise DeixisError("the viewer needs at least one target")
        self.policy = policy
        self.rule = policy_rule(policy)  # of the reward, the angle and the drawn ray
        self.goals = list(goals)
        self.goal_index = 0
        self.goal = self.goals[0]
        self.env = policy_env(policy, 1)
        self.follow = bool(follow)
        if self.follow and not self.env.with_phase:
            episode_s = float("inf")
        self.episode_s, self.hold_steps = float(episode_s), int(round(hold_s * 30))
        self.rng = np.random.default_rng(seed)
        self.dt = self.env.control_dt
        self.paused = False
        self.steps = 0  # control steps simulated since construction
        self._pending: list[int] = []  # keys arrive on the window's thread; they are applied in step()
        self._new_goal: Goal | None = None  # the latest set_target (drags send many; only the last counts)
        self._goal_lock = threading.Lock()
        from deixis.evaluation.protocol import observes_withdrawal

        self.can_withdraw = observes_withdrawal(policy)
        if self.can_withdraw:
            self.key_table = KEY_TABLE[:-1] + (WITHDRAW_KEY,) + KEY_TABLE[-1:]
            self.key_help = KEY_HELP + "   Delete: withdraw the target"
        self.note = ""  # a one-off remark for the status line (why a key did nothing)
        self._withdraw_now = False
        self.restart()

    def restart(self) -> None:
        from deixis.evaluation.protocol import reset_at_rest

        self.obs, _ = reset_at_rest(self.env, self.goal.target[None], [self.goal.hand], np.array([self.episode_s]))
        start = self.env.evaluate_rewards()
        self.reward, self.angle = float(start["reward_pointing"][0]), float(start["pointing_angle"][0])
        self.best_reward = self.reward
        self.ended_for = -1  # control steps since the episode ended; -1 while it runs
        self.fell = False
        self.withdrawn = False
        self.note = ""

    def handle_key(self, key: int) -> None:
        self._pending.append(int(key))

    def set_target(self, target, hand: str | None = None, label: str = "your target") -> None:
        """Point at world position ``target`` (m) with ``hand`` (None: the hand on the target's side) from the
        next step on. Safe from any thread (a viewer's callbacks): the goal is applied in ``step``."""
        target = np.array(target, dtype=float).reshape(3)
        if not np.isfinite(target).all():
            raise DeixisError(f"target {target.tolist()}: give finite coordinates")
        if hand is None:
            hand = "left" if target[1] > 0.05 else "right"
        if hand not in ("right", "left"):
            raise DeixisError(f"hand must be right or left, got {hand!r}")
        with self._goal_lock:
            self._new_goal = Goal(target, hand, label)

    def withdraw(self) -> None:
        """Withdraw the current target from the next step on (any thread): a policy that sees withdrawals
        retracts; for any other the status line says why nothing happens."""
        self._withdraw_now = True

    def _retarget(self, goal: Goal) -> None:
        self.goal = goal
        if self.follow and self.ended_for < 0:  # the running episode turns toward the new goal
            self.obs = self.env.set_goal(goal.target, goal.hand)
            self.withdrawn = False
            start = self.env.evaluate_rewards()
            self.reward, self.angle = float(start["reward_pointing"][0]), float(start["pointing_angle"][0])
            self.best_reward = self.reward
        else:
            self.restart()

    def _apply(self, key: int) -> None:
        if key == KEY_SPACE:
            self.paused = not self.paused
            return
        if key in (KEY_UP, KEY_DOWN):
            self.goal_index = (self.goal_index + (1 if key == KEY_UP else -1)) % len(self.goals)
            self.goal = self.goals[self.goal_index]
        elif key == KEY_ENTER:
            low, high = np.array(RANDOM_TARGET_BOX).T
            target = self.rng.uniform(low, high)
            self.goal = Goal(target, "left" if target[1] > 0 else "right", "random target")
        elif key in (KEY_LEFT, KEY_RIGHT):
            self.goal = Goal(self.goal.target, "left" if key == KEY_LEFT else "right", self.goal.label)
        elif key == KEY_DELETE:
            self.withdraw()
            return
        elif key != KEY_BACKSPACE:
            return
        self.restart()

    def step(self) -> np.ndarray:
        """Apply pending keys, advance one control step (unless paused) and return the pose (qpos)."""
        while self._pending:
            self._apply(self._pending.pop(0))
        with self._goal_lock:
            goal, self._new_goal = self._new_goal, None
        if goal is not None:
            self._retarget(goal)
        if self._withdraw_now:
            self._withdraw_now = False
            if not self.can_withdraw:
                self.note = f"{self.policy.name} cannot retract: it was not trained to see a withdrawal"
            elif self.ended_for < 0 and not self.withdrawn:
                self.obs = self.env.withdraw()
                self.withdrawn = True
        if self.paused:
            return self.qpos
        if self.ended_for >= 0:
            self.ended_for += 1
            if self.ended_for > self.hold_steps:
                self.restart()
            return self.qpos
        self.obs, _, terminated, truncated, info = self.env.step(self.policy.act(self.obs, deterministic=True))
        self.steps += 1
        self.reward, self.angle = float(info["reward_pointing"][0]), float(info["pointing_angle"][0])
        self.best_reward = max(self.best_reward, self.reward)
        if terminated[0] or truncated[0]:
            self.fell = bool(terminated[0])
            self.ended_for = 0
        return self.qpos

    @property
    def qpos(self) -> np.ndarray:
        return np.array(self.env.physics.qpos[0])

    @property
    def target(self) -> np.ndarray:
        return self.goal.target

    @property
    def hand(self) -> str:
        return self.goal.hand

    @property
    def view_target(self) -> np.ndarray:
        """What the camera frames with the character."""
        return self.goal.target

    def status(self) -> str:
        x, y, z = self.goal.target
        state = self.state
        note = f"\n{self.note}" if self.note else ""
        return (f"{self.policy.name}: {self.goal.label}, {self.goal.hand} hand, target ({x:.2f}, {y:.2f}, {z:.2f}) m\n"
                f"{state}: reward {self.reward:.3f} (best {self.best_reward:.3f}), "
                f"{angle_label(self.rule)} {np.degrees(self.angle):.1f} deg{note}")

    @property
    def state(self) -> str:
        """paused, fell, holding (the episode's end), retracting (its target withdrawn) or pointing."""
        if self.paused:
            return "paused"
        if self.fell:
            return "fell"
        if self.ended_for >= 0:
            return "holding"
        return "retracting" if self.withdrawn else "pointing"

    def close(self) -> None:
        self.env.close()


class ClipPlayback:
    """A recorded clip played in a loop at the control rate; the target of the movement under way is shown, with
    the pointing ray of the clip's rule: the one ``deixis generate`` recorded (the policy's own,
    ``meta["pointing_rule"]``), else the paper's forearm rule (a recording has no policy of its own). Its
    status line says where the movement is (its phases, from the clip's annotation) and the pointing angle."""

    key_help, key_table = CLIP_KEY_HELP, CLIP_KEY_TABLE

    def __init__(self, clip: MotionClip, name: str = "clip", rate_hz: float = 30.0):
        from deixis.body import humanoid
        from deixis.pointing import RULES

        if clip.n_frames < 2:
            raise DeixisError(f"{name}: a clip needs at least 2 frames to play, it has {clip.n_frames}")
        self.clip, self.name, self.dt = clip, name, 1.0 / rate_hz
        rule = clip.meta.get("pointing_rule")
        self.rule = rule if rule in RULES else "forearm"
        self.humanoid = humanoid()
        self.time = 0.0
        self.paused = False
        self._pending: list[int] = []

    def handle_key(self, key: int) -> None:
        self._pending.append(int(key))

    def step(self) -> np.ndarray:
        while self._pending:
            key = self._pending.pop(0)
            if key == KEY_SPACE:
                self.paused = not self.paused
            elif key == KEY_BACKSPACE:
                self.time = 0.0
        if not self.paused:
            self.time += self.dt
            if self.time > self.clip.duration:
                self.time = 0.0
        return self.qpos

    @property
    def qpos(self) -> np.ndarray:
        root_pos, root_quat, joints = self.clip.sample(np.array([self.time]))
        return self.humanoid.qpos(root_pos[0], root_quat[0], joints[0])

    def _movement(self):
        for movement in self.clip.movements:
            if movement.start <= self.time <= movement.end:
                return movement
        return None

    @property
    def target(self) -> np.ndarray | None:
        movement = self._movement()
        if movement is None or movement.target_id is None:
            return None
        target = self.clip.target(movement.target_id)
        return None if target is None else target.position

    @property
    def hand(self) -> str | None:
        movement = self._movement()
        return None if movement is None else movement.hand

    @property
    def view_target(self) -> np.ndarray | None:
        """What the camera frames with the character: the target under way, else the clip's first."""
        target = self.target
        if target is None and self.clip.targets:
            target = self.clip.targets[0].position
        return target

    def phase(self) -> str:
        """Where the clip is: "rest", or the phase of the movement under way, by its annotation."""
        m = self._movement()
        if m is None:
            return "rest" if self.clip.movements else "no movement annotated (this format keeps poses only)"
        if self.time < m.rise_end:
            return f"{m.hand} hand rising (apex at {m.rise_end:.2f} s)"
        if self.time < m.hold_end:
            return f"{m.hand} hand holding (apex at {m.rise_end:.2f} s)"
        return f"{m.hand} hand returning"

    def status(self) -> str:
        from deixis.pointing import pose_pointing_angle

        lines = [f"{self.name}: t = {self.time:.2f} / {self.clip.duration:.2f} s, {self.phase()}"]
        target, hand = self.target, self.hand
        if target is not None and hand is not None:
            pose = self.humanoid.fk(*self.clip.sample(np.array([self.time])))
            angle = float(pose_pointing_angle(pose, hand, target, self.rule)[0])
            x, y, z = target
            lines.append(f"target ({x:.2f}, {y:.2f}, {z:.2f}) m, {angle_label(self.rule)} {np.degrees(angle):.1f} deg")
        return "\n".join(lines)

    def close(self) -> None:
        pass
