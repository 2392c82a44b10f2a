"""Optional Meshcat visualization of the station and an offline HTML replay.

Library code never starts Meshcat: pass a ``pydrake.geometry.Meshcat`` you created
(``StartMeshcat()`` in a notebook, ``Meshcat()`` in a script).  Recording and export::

    meshcat.StartRecording()
    simulator.AdvanceTo(2.0)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    export_html(meshcat, "replay.html")   # self-contained, works offline
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["add_visualization", "export_html"]


def add_visualization(
    builder, scene_graph, meshcat, *, publish_period_s: float = 1.0 / 32.0, contacts: bool = True
):
    """Add illustration geometry (and contact forces) to ``builder`` for ``meshcat``.

    Returns the ``MeshcatVisualizer``.  Contact arrows need the plant named
    ``"plant"`` in the builder (``AddMultibodyPlant`` does that).
    """
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=publish_period_s)
    viz = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    if contacts:
        plant = builder.GetSubsystemByName("plant")
        ContactVisualizer.AddToBuilder(
            builder,
            plant,
            meshcat,
            ContactVisualizerParams(publish_period=publish_period_s, newtons_per_meter=200.0),
        )
    return viz


def export_html(meshcat, path: str | os.PathLike) -> Path:
    """Write ``meshcat.StaticHtml()`` (scene and recording, no server needed) to ``path``.

    Atomic (:func:`affordance._datafile.atomic_write`).
    """
    from affordance._datafile import atomic_write_text

    path = Path(path)
    atomic_write_text(path, meshcat.StaticHtml())
    return path
