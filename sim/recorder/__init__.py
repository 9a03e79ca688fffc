"""The recorder package: everything the testbed sends to rerun and reads back from it.

* :mod:`sim.recorder.frames`: entity paths of MuJoCo bodies, parent-relative poses, geom archetypes.
* :mod:`sim.recorder.core`: the :class:`Recorder` (file / viewer sinks, batched transforms and
  scalars, column-wise series on any timeline).
* :mod:`sim.recorder.streams`: a run's sensor streams sent column-wise (:func:`log_stream_data`).
* :mod:`sim.recorder.blueprints`: viewer layouts (:func:`blueprint_for`) and the check that every
  view has data on the timeline the layout opens on (:func:`views_without_data`).
* :mod:`sim.recorder.readback`: :func:`read_recording`, a ``.rrd`` file back as numpy.
"""

from .blueprints import DEFAULT_IMAGE_PATHS, blueprint_for, blueprint_views, grasp_blueprint, views_without_data
from .core import Recorder, RecordingLayoutWarning
from .frames import body_entity_paths, model_bounds
from .readback import EntityLog, read_recording
from .streams import log_stream_data
from .timelines import SIM_TIMELINE

__all__ = [
    "Recorder",
    "RecordingLayoutWarning",
    "EntityLog",
    "read_recording",
    "blueprint_for",
    "grasp_blueprint",
    "blueprint_views",
    "views_without_data",
    "body_entity_paths",
    "model_bounds",
    "log_stream_data",
    "SIM_TIMELINE",
    "DEFAULT_IMAGE_PATHS",
]

# Names of the single-module recorder that code and tests import, kept importable from here.
from .core import _DEFAULT_BATCH_ROWS, _BodyBuffer, _discard, _ScalarBuffer  # noqa: E402,F401
from .frames import (  # noqa: E402,F401
    _CONJ_PRODUCT_XYZW,
    _INFINITE_PLANE_HALF_EXTENT_M,
    _MJ_DEFAULT_GEOM_RGBA,
    _PLANE_HALF_THICKNESS_M,
    _BodyLayout,
    _geom_archetype,
    _geom_rgba,
    _hfield_archetype,
    _make_layout,
    _mesh_archetype,
    _relative_poses,
    _resolve_bodies,
    _rgba_u8,
    _sanitize,
    _vertex_normals,
)
from .readback import (  # noqa: E402,F401
    _CHANNEL_DTYPES,
    _COLOR_MODEL_CHANNELS,
    _decode_column,
    _decode_image,
    _decode_tensor,
)
