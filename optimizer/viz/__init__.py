"""Pictures: the geometry of a scene and its drawing with matplotlib.

Pictures: the geometry of a scene (robot skeleton, ellipsoid, polytope, direction) and its drawing
with matplotlib; and a design optimum's picture (:mod:`.design_picture`).
"""

from .scene import Scene, build_scene

__all__ = ["Scene", "build_scene"]
