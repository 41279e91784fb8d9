"""The live page's controls beside the typed target: the target's sliders, the controller's mode
(the torque law), its reference and its gains. Each change makes a new controller from the
current state at the next chunk (:meth:`gazectl.view.loop.LiveLoop.set_controller`); a value the
controller refuses is reported in the status line and not taken. Choosing a profile resets the
mode, reference and gains to the profile's."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict

import numpy as np

from .loop import GAINS, LAWS, REFERENCES, LiveLoop, face, profile_config

#: Each gain's unit on the page.
GAIN_UNITS = {"neck_lambda": "1/s", "neck_k": "rad/s^2", "eye_lambda": "1/s", "eye_k": "rad/s^2"}
#: How far the target's sliders reach from the face [m].
SLIDER_REACH = 2.0


class TargetSliders:
    """x, y, z sliders [m, base frame] for the target, within :data:`SLIDER_REACH` of the face.

    Args:
        gui: the server's ``gui``.
        loop: the live loop.
        moved: called with the new point after a slider moved it.
    """

    def __init__(self, gui: Any, loop: LiveLoop, moved: Callable[[np.ndarray], None]) -> None:
        o, _, _ = face(loop.head)
        t = loop.target
        self.sliders = []
        self._syncing = False
        with gui.add_folder("target sliders [m]"):
            for i, axis in enumerate("xyz"):
                lo, hi = float(o[i] - SLIDER_REACH), float(o[i] + SLIDER_REACH)
                s = gui.add_slider(f"target {axis} [m]", lo, hi, 0.005, float(np.clip(t[i], lo, hi)))
                self.sliders.append(s)

                @s.on_update
                def _(_: Any) -> None:
                    if self._syncing:
                        return
                    p = np.array([float(x.value) for x in self.sliders])
                    loop.set_target(p)
                    moved(p)

    def show(self, p: np.ndarray) -> None:
        """The sliders at ``p`` [m] (a target set elsewhere), without commanding it again."""
        self._syncing = True
        try:
            for s, x in zip(self.sliders, p):
                s.value = float(np.clip(x, s.min, s.max))
        finally:
            self._syncing = False


class ControllerPanel:
    """The profile, the mode (torque law), the reference and the gains.

    Args:
        gui: the server's ``gui``.
        loop: the live loop.
        report: called with a message when a setting is refused.
    """

    def __init__(self, gui: Any, loop: LiveLoop, profiles: Any, report: Callable[[str], None]) -> None:
        self.loop, self.report = loop, report
        cfg = loop.config
        self._syncing = False
        self.profile = gui.add_dropdown("profile", profiles, initial_value=loop.state.profile)
        self.mode = gui.add_dropdown("mode (law)", LAWS, initial_value=cfg.law)
        self.reference = gui.add_dropdown("reference", REFERENCES, initial_value=cfg.reference)
        self.gains: Dict[str, Any] = {}
        with gui.add_folder("gains"):
            for g in GAINS:
                self.gains[g] = gui.add_number(f"{g} [{GAIN_UNITS[g]}]", float(getattr(cfg, g)), min=1e-3, step=0.1)

        @self.profile.on_update
        def _(_: Any) -> None:
            name = str(self.profile.value)
            self.loop.set_profile(name)
            self._show(profile_config(name))

        for handle in (self.mode, self.reference, *self.gains.values()):
            handle.on_update(lambda _: self._changed())

    def _show(self, cfg: Any) -> None:
        self._syncing = True
        try:
            self.mode.value = cfg.law
            self.reference.value = cfg.reference
            for g, h in self.gains.items():
                h.value = float(getattr(cfg, g))
        finally:
            self._syncing = False

    def overrides(self) -> Dict[str, Any]:
        """The page's settings as :meth:`LiveLoop.set_controller` takes them."""
        out: Dict[str, Any] = {"law": str(self.mode.value), "reference": str(self.reference.value)}
        out.update({g: float(h.value) for g, h in self.gains.items()})
        base = dataclasses.asdict(profile_config(str(self.profile.value)))
        return {k: v for k, v in out.items() if base[k] != v}

    def _changed(self) -> None:
        if self._syncing:
            return
        try:
            self.loop.set_controller(str(self.profile.value), **self.overrides())
        except (TypeError, ValueError) as e:
            self.report(f"controller setting not taken: {e}")
