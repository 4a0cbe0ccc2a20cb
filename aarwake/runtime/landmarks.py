"""Wake landmarks and the region rule, in one name: what the FMU slaves, the native builder and the tests import.

numpy only (the FMU embeds it). The record (where the tip vortices, the kink's line vortex and
the sheet are) is :mod:`.landmark_record`, the CG's distances to them :mod:`.landmark_distances`
(docs/table_format.md, "Landmarks"), the region rule of docs/accuracy.md :mod:`.trust_rule`;
this module re-exports their public names.
"""

from .landmark_distances import (
    DISTANCE_NAMES,
    NO_KINK_DISTANCE_M,
    PointDistances,
    Station,
    distances,
    distances_point,
    polyline_distance,
    station_at,
)
from .landmark_record import (
    KINK_MIN_SLOPE_CHANGE,
    LANDMARK_KEYS,
    LandmarkError,
    Landmarks,
    compute_landmarks,
    landmark_arrays,
    landmarks_of,
    line_vortex_crossings,
    read_landmarks,
    streamwise_vorticity,
    tip_and_kink_indices,
    vorticity_centroid,
)
from .trust_rule import region_sizes_spans, trusted_point, untrusted_cause, untrusted_reason, untrusted_text

__all__ = [
    "Landmarks",
    "LandmarkError",
    "compute_landmarks",
    "landmarks_of",
    "landmark_arrays",
    "read_landmarks",
    "line_vortex_crossings",
    "tip_and_kink_indices",
    "streamwise_vorticity",
    "vorticity_centroid",
    "polyline_distance",
    "distances_point",
    "distances",
    "PointDistances",
    "Station",
    "station_at",
    "untrusted_reason",
    "untrusted_cause",
    "untrusted_text",
    "trusted_point",
    "region_sizes_spans",
    "LANDMARK_KEYS",
    "KINK_MIN_SLOPE_CHANGE",
    "NO_KINK_DISTANCE_M",
    "DISTANCE_NAMES",
]
