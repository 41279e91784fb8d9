"""Robot descriptions: heads read from and written to files.

This package owns every file format a head comes from or goes to: URDF and MJCF in (recognising a
neck, eyes or a pan-tilt unit in a whole robot's file, through Pinocchio's and MuJoCo's own
parsers: :mod:`.tree`, :mod:`.chains`, :mod:`.build`, :mod:`.read`), URDF and MJCF out
(:mod:`.urdf_export`, :mod:`.mjcf_export`: a head as a file a simulator or a robot stack reads), and
gazectl's own DH model files (:mod:`.model_file`, JSON/TOML). It imports the heads of
:mod:`gazectl.heads`; the heads never import it back: importing this package registers its writers
as the heads' ``to_urdf`` / ``to_mjcf``.
"""

from ..heads.base import register_writer
from .mjcf_export import to_mjcf
from .model_file import load_model, model_from_dict
from .read import from_mjcf, from_urdf, load_mjcf, load_urdf
from .recognition import GEOMETRIC_TOLERANCE
from .urdf_export import to_urdf

register_writer("urdf", to_urdf)
register_writer("mjcf", to_mjcf)

__all__ = ["GEOMETRIC_TOLERANCE", "from_mjcf", "from_urdf", "load_mjcf", "load_model", "load_urdf", "model_from_dict", "to_mjcf", "to_urdf"]
