"""``gazectl view``: the head in the browser (viser), live against the plant or replaying a run.

* :class:`LiveLoop` (:mod:`gazectl.view.loop`) runs the one loop (:func:`gazectl.sim.simulate`)
  in short chunks paced to the wall clock, the target and the profile changeable between chunks;
  it needs no browser library.
* :mod:`gazectl.view.app` serves the page (needs the ``view`` extra: ``pip install gazectl[view]``).
* :func:`load_run` reads back what ``gazectl simulate ... --out DIR`` writes, for a replay.
"""

from .loop import PLANTS, PROFILES, LiveLoop, LiveState, default_target, profile_config
from .replay import Recording, load_run

__all__ = ["PLANTS", "PROFILES", "LiveLoop", "LiveState", "Recording", "default_target", "load_run", "profile_config"]
