"""The Lesson tab: exercises from the thesis, each with a prediction, a check of the student's own run, and why.

A check reads only the session's :class:`~app.sim.runs.RunLog` (what the simulation did
since the last Reset), never what the student says; the prediction is kept beside
the verdict for the teacher.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.page.biped_texts import biped_text
from app.page.language import N_, Translate
from app.page.texts import Texts
from app.sim.runs import RunLog

MIN_STEPS = 10
"""Steps a run must have walked (without falling) before most checks judge it."""


@dataclass(frozen=True)
class Verdict:
    passed: bool
    detail: str  # what the check measured, in a sentence


@dataclass(frozen=True)
class Exercise:
    key: str
    title: str
    task: str  # what to do, in Markdown
    predict: str  # the prediction prompt
    check: Callable[..., Verdict]  # (run, t=translator)
    why: str  # the explanation shown after the check


def _walked(run: RunLog, t: Translate, steps: int = MIN_STEPS) -> str | None:
    """Why the run cannot be judged yet (None: it can)."""
    if run.fall is not None:
        return t("the robot fell at step {steps}; press Reset and try again").format(steps=run.fall.steps)
    if run.step_count < steps:
        return t("walk at least {steps} steps first (now {count})").format(steps=steps, count=run.step_count)
    return None


def check_speed(run: RunLog, target: float = 0.8, tolerance: float = 0.05, *, t: Translate = N_) -> Verdict:
    """Mean speed of the last five settled steps within ``tolerance`` of ``target`` m/s."""
    if problem := _walked(run, t):
        return Verdict(False, problem)
    speed = run.mean_speed(last=5)
    assert speed is not None
    ok = abs(speed - target) <= tolerance
    detail = t("mean speed over the last 5 steps {speed:.2f} m/s at v_d = {v_d:.2f}")
    return Verdict(ok, detail.format(speed=speed, v_d=run.params.gait.v_d))


def check_long_step(run: RunLog, longest_thesis: float = 0.4, margin: float = 0.15, *, t: Translate = N_) -> Verdict:
    """Walked 15 steps with T_step at least ``margin`` s longer than the thesis's."""
    if problem := _walked(run, t, 15):
        return Verdict(False, problem)
    T = run.params.gait.T_step
    ok = T >= longest_thesis + margin - 1e-9
    more = "" if ok else t("; try longer than {T:.2f} s").format(T=longest_thesis + margin)
    return Verdict(
        ok, t("walked {steps} steps with T_step = {T:.2f} s{more}").format(steps=run.step_count, T=T, more=more)
    )


def check_overshoot(run: RunLog, overshoot: float = 0.2, *, t: Translate = N_) -> Verdict:
    """Under the thesis's law with no posture integral reset, touchdown speed above v_d by ``overshoot``."""
    gait = run.params.gait
    if gait.strategy != "thesis" or run.params.get("posture_reset") != "never":
        return Verdict(False, t("use the thesis's law with the posture integral never reset (preset thesis-final)"))
    if problem := _walked(run, t):
        return Verdict(False, problem)
    speed = run.touchdown_speed()
    assert speed is not None
    ok = speed >= gait.v_d + overshoot
    return Verdict(ok, t("touchdown speed {speed:.2f} m/s against v_d = {v_d:.2f}").format(speed=speed, v_d=gait.v_d))


def check_no_overshoot(run: RunLog, tolerance: float = 0.12, *, t: Translate = N_) -> Verdict:
    """Under the thesis's law with a posture integral reset, touchdown speed within ``tolerance`` of v_d."""
    gait = run.params.gait
    if gait.strategy != "thesis":
        return Verdict(False, t("keep the thesis's law (strategy thesis) and change only the posture integral"))
    if problem := _walked(run, t):
        return Verdict(False, problem)
    speed = run.touchdown_speed(last=6)
    assert speed is not None
    ok = run.params.get("posture_reset") != "never" and abs(speed - gait.v_d) <= tolerance
    reset = run.params.get("posture_reset")
    detail = t("touchdown speed {speed:.2f} m/s against v_d = {v_d:.2f}, posture integral: {reset}")
    return Verdict(ok, detail.format(speed=speed, v_d=gait.v_d, reset=reset))


def check_push(run: RunLog, strongest: float = 0.6, after: int = 8, *, t: Translate = N_) -> Verdict:
    """A forward push of at least ``strongest`` m/s of velocity change, then ``after`` more steps standing."""
    pushes = [push for push in run.pushes if push.delta_v >= strongest - 1e-9]
    if not pushes:
        largest = max((push.delta_v for push in run.pushes), default=0.0)
        detail = t("largest push so far gave Δv = {largest:.2f} m/s; push with Δv ≥ {strongest:.2f}")
        return Verdict(False, detail.format(largest=largest, strongest=strongest))
    if run.fall is not None:
        detail = t("the robot fell at step {steps} after a Δv = {dv:.2f} push")
        return Verdict(False, detail.format(steps=run.fall.steps, dv=pushes[0].delta_v))
    walked = run.step_count - pushes[0].at_step
    ok = walked >= after
    detail = t("Δv = {dv:.2f} m/s push, then {walked} steps walked (needs {after})")
    return Verdict(ok, detail.format(dv=pushes[0].delta_v, walked=walked, after=after))


def check_point_feet(run: RunLog, *, t: Translate = N_) -> Verdict:
    """A run of the point-feet robot under the thesis's law that fell: the thesis's first result."""
    if run.params.variant != "point-feet" or run.params.gait.strategy != "thesis":
        return Verdict(
            False, t("choose the robot version point-feet and Foot placement thesis, press Reset and let it go")
        )
    if run.fall is None:
        return Verdict(False, t("still standing after {steps} steps: wait for it").format(steps=run.step_count))
    detail = t("the point-feet robot fell at step {steps}: {reason}")
    return Verdict(True, detail.format(steps=run.fall.steps, reason=biped_text(run.fall.reason, t)))


EXERCISES = (
    Exercise(
        "speed",
        N_("1. Walk at 0.8 m/s"),
        N_("Set **v_d** so that the robot's mean speed is **0.8 m/s** (±0.05) over five steps."),
        N_(
            "Which v_d do you need? Under the regression law v_d is the mean speed; under the thesis's law, "
            "the touchdown speed."
        ),
        check_speed,
        N_(
            "The regression law keeps the mean speed near v_d, a few per cent under it: the LIPM's speed dips in "
            "mid-step, and the law learns the real robot's step-to-step map rather than trusting the model."
        ),
    ),
    Exercise(
        "long_step",
        N_("2. The longest step"),
        N_("Find a **T_step** at least 0.15 s longer than the thesis's 0.4 s that still walks 15 steps."),
        N_("How long can a step last before the robot falls? (T_c = 0.34 s)"),
        check_long_step,
        N_(
            "The pendulum's speed grows like cosh(T/T_c) over a step: a long step lets the body run away from the "
            "foot, so placing the next foot must correct more, and beyond about T_step = 2 T_c it cannot."
        ),
    ),
    Exercise(
        "overshoot",
        N_("3. The thesis's overshoot"),
        N_(
            "On pymunk, choose the preset **thesis-final** and reproduce the thesis's result: the robot walks much"
            " faster than v_d."
        ),
        N_("How fast will it walk with v_d = 0.6 m/s?"),
        check_overshoot,
        N_(
            "The thesis measured about 1.0 m/s against 0.6. The posture controller's integral keeps the torso "
            "leaning, and a lean shifts where the foot lands: a few centimetres per step is enough (dv/dp = −4.4 /s)."
        ),
    ),
    Exercise(
        "posture",
        N_("4. Remove the overshoot"),
        N_(
            "Keep the thesis's law and set **Posture integral** (Leg exchange folder) so the touchdown speed comes "
            "within 0.12 m/s of v_d."
        ),
        N_("Which reset of the posture integral removes the lean?"),
        check_no_overshoot,
        N_(
            "Resetting the hip's posture integral at each leg exchange stops the lean building up across steps, "
            "so the feet land where the LIPM law asks and the touchdown speed comes back to v_d."
        ),
    ),
    Exercise(
        "push",
        N_("5. Survive a strong push"),
        N_("Set the push impulse so **Δv ≥ 0.6 m/s**, push forward, and keep walking for 8 more steps."),
        N_("What is the largest Δv the robot will survive? (iCub: about 0.23 m/s)"),
        check_push,
        N_(
            "A push adds speed the next foothold must take out. The foot-placement law steps further ahead to "
            "catch the body, like the capture point ξ = x + ẋ T_c: the bigger the push, the longer the catching step."
        ),
    ),
    Exercise(
        "point_feet",
        N_("6. Why point feet fall"),
        N_("Choose the robot version **point-feet** and **Foot placement** thesis, press Reset and watch it."),
        N_("How many steps will it take before it falls? (The thesis: 4.)"),
        check_point_feet,
        N_(
            "A point foot cannot push on the ground with an ankle torque, so nothing holds the torso's pitch or "
            "trims the speed within a step: every error grows as the pendulum's exp(t/T_c) until the robot tips over. "
            "Only the next foothold can take an error out: switch back to the regression law, whose point feet have "
            "gains of their own, and they walk."
        ),
    ),
)


class LessonTab:
    """The exercises in one tab; each Check runs in the loop thread (``run_soon``) on the session's RunLog."""

    def __init__(
        self,
        gui: viser.GuiApi,
        run_soon: Callable[[Callable[[], None]], None],
        run_log: Callable[[], RunLog],
        report: Callable[[str, str, Verdict], None],
    ) -> None:
        self._run_soon, self._run_log, self._report = run_soon, run_log, report
        self._t = Texts.of(gui)
        gui.add_markdown(N_("Predict first, then do it in the simulation and press **Check my run**."))
        self.results: dict[str, viser.GuiMarkdownHandle] = {}
        self._shown: dict[str, tuple[Exercise, str, RunLog]] = {}  # each verdict shown: the prediction, the run
        for exercise in EXERCISES:
            with gui.add_folder(exercise.title):  # Open: viser's folder header is not reachable by Tab.
                gui.add_markdown(exercise.task)
                prediction = gui.add_text(N_("Your prediction"), "", hint=exercise.predict)
                button = gui.add_button(N_("Check my run"), hint=N_("Judges the run since the last Reset."))
                self.results[exercise.key] = gui.add_markdown("")
                button.on_click(lambda _, e=exercise, p=prediction: self._run_soon(lambda: self._check(e, p.value)))
        self._t.on_switch(self._say_again)

    def _check(self, exercise: Exercise, prediction: str) -> None:
        run = self._run_log().snapshot()
        self._shown[exercise.key] = (exercise, prediction, run)
        self._report(exercise.key, prediction, self._show(exercise, prediction, run))

    def _show(self, exercise: Exercise, prediction: str, run: RunLog) -> Verdict:
        """Show the verdict of ``exercise`` on ``run``, in the page's language."""
        t = self._t
        verdict = exercise.check(run, t=t)
        mark = "✅ " + t("**Passed**") if verdict.passed else "❌ " + t("**Not yet**")
        why = "\n\n" + t("*Why:* {why}").format(why=t(exercise.why)) if verdict.passed else ""
        said = "\n\n" + t("You predicted: {prediction}").format(prediction=prediction) if prediction.strip() else ""
        self.results[exercise.key].content = f"{mark}: {verdict.detail}.{said}{why}"
        return verdict

    def _say_again(self) -> None:
        """After a switch of the page's language: the verdicts shown, in the new one (judged on the same runs)."""
        for exercise, prediction, run in self._shown.values():
            self._show(exercise, prediction, run)
