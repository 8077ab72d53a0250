"""3-D replay of a docking run in meshcat: a self-contained HTML file, or live on 127.0.0.1.

A thin layer over Pinocchio's :class:`~pinocchio.visualize.MeshcatVisualizer` (the robot,
from its URDF's visuals) and meshcat (the rest of the scene, and its animation player):

- :mod:`~ffdock.viz.scene`: the run checked and resampled, the scene drawn and keyframed;
- :mod:`~ffdock.viz.replay`: :func:`write_html`, :func:`record_animation`;
- :mod:`~ffdock.viz.live`: meshcat's server on 127.0.0.1 only, :func:`play`.

``meshcat`` is the optional extra ``ffdock[viz]``; it is imported only inside the functions
that need it, so the rest of ffdock works without it.
"""

from ..errors import RenderError
from .live import play
from .replay import MAX_HTML_BYTES, record_animation, write_html

__all__ = ["MAX_HTML_BYTES", "RenderError", "play", "record_animation", "write_html"]
