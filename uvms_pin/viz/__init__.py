"""The 3-D view (meshcat, an optional dependency): robot, regions, paths, arrows, replays.

``pip install 'uvms-pin[viz]'``. Earth-frame NED is turned into meshcat's
z-up world at one node only (:data:`NED_TO_MESHCAT`).
"""

from .export import REPLAY_SECONDS, export_html, scene, view
from .viewer import NED_TO_MESHCAT, Viewer

__all__ = ["NED_TO_MESHCAT", "REPLAY_SECONDS", "Viewer", "export_html", "scene", "view"]
