# Types of the compiled module (src/*.rs). Private: use the documented wrappers in vsamesh.
from typing import Any, Callable, Optional, Tuple, TypedDict, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DEFAULT_CHORD_THRESHOLD",
    "DEFAULT_ITERATIONS",
    "DEFAULT_K",
    "DEFAULT_NEIGHBORS",
    "DEFAULT_REFINE_ITERATIONS",
    "DEFAULT_SEED",
    "DEFAULT_SMOOTH_ANGLE",
    "DEFAULT_SMOOTH_FACES",
    "DEFAULT_TELEPORT_EVERY",
    "DEFAULT_TELEPORT_MAX",
    "Engine",
    "__version__",
    "distortion",
    "hausdorff",
    "info",
    "load",
    "partition",
    "partition_points",
    "proxy_colors",
    "repair",
    "save",
    "start_threads",
    "triangulate",
]
__version__: str
DEFAULT_CHORD_THRESHOLD: float
DEFAULT_ITERATIONS: int
DEFAULT_K: int
DEFAULT_NEIGHBORS: int
DEFAULT_REFINE_ITERATIONS: int
DEFAULT_SEED: int
DEFAULT_SMOOTH_ANGLE: float
DEFAULT_SMOOTH_FACES: int
DEFAULT_TELEPORT_EVERY: int
DEFAULT_TELEPORT_MAX: int

_Progress = Optional[Callable[[str, Optional[int], Optional[int], float], Any]]

class _PartitionOptions(TypedDict):
    """The partition options of `partition` and `partition_points` (src/engine.rs,
    `partition_options`), as `vsamesh._api._partition_options` builds them."""

    k: Optional[int]
    metric: str
    seeding: str
    seed: int
    iterations: int
    tolerance: Optional[float]
    max_error: Optional[float]
    max_relative_error: Optional[float]
    refine_iterations: int
    teleport_every: int
    teleport_max: int
    smoothing: Optional[Tuple[float, int]]
    weights: Optional[NDArray[np.float64]]
    raise_k: bool
    assign: str
    components: str

_ProxyArrays = Tuple[
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.int64],
]

@final
class Engine:
    def __new__(
        cls,
        vertices: NDArray[np.float64],
        faces: NDArray[np.uint32],
        metric: str,
        weights: Optional[NDArray[np.float64]],
        smoothing: Optional[Tuple[float, int]],
        threads: Optional[int] = None,
        components: str = "auto",
    ) -> Engine: ...
    def copy(self) -> Engine: ...
    @property
    def threads(self) -> Optional[int]: ...
    def set_threads(self, threads: Optional[int]) -> None: ...
    def seed(self, k: int, method: str, seed: int) -> None: ...
    def seed_faces(self, faces: list[int]) -> None: ...
    def iterate(self) -> float: ...
    def run(self, n: int, progress: _Progress = None) -> float: ...
    def run_to_convergence(
        self, tolerance: float, max_iterations: int, progress: _Progress = None
    ) -> float: ...
    def run_keep_best(
        self, max_iterations: int, tolerance: Optional[float], progress: _Progress = None
    ) -> float: ...
    def add_proxies(self, n: int) -> int: ...
    def merge(self, i: int, j: int) -> None: ...
    def best_merge(self) -> Optional[Tuple[int, int, float]]: ...
    def merge_best(self) -> Optional[Tuple[int, int, float]]: ...
    def split(self, i: int) -> None: ...
    def split_regions(self, regions: list[int]) -> int: ...
    def teleport(self) -> bool: ...
    def set_weights(self, weights: Optional[NDArray[np.float64]]) -> None: ...
    def set_teleport_every(self, n: int) -> None: ...
    def set_teleport_max(self, n: int) -> None: ...
    def set_assignment(self, assignment: str) -> None: ...
    @property
    def assignment(self) -> str: ...
    def teleport_batch(self, max: int) -> int: ...
    def extract_mesh(
        self,
        chord_criterion: str,
        chord_threshold: Optional[float],
        polygon_angle: float,
        flip_edges: bool,
        max_deviation: Optional[float] = None,
        report: bool = False,
        placement: str = "anchors",
    ) -> dict[str, Any]: ...
    def adjacent_regions(self) -> NDArray[np.int64]: ...
    @property
    def labels(self) -> NDArray[np.int32]: ...
    @property
    def proxies(self) -> _ProxyArrays: ...
    @property
    def face_normals(self) -> NDArray[np.float64]: ...
    @property
    def error(self) -> float: ...
    @property
    def history(self) -> NDArray[np.float64]: ...
    @property
    def seeding_error(self) -> float: ...
    @property
    def num_proxies(self) -> int: ...
    @property
    def num_faces(self) -> int: ...
    @property
    def num_components(self) -> int: ...
    @property
    def metric(self) -> str: ...

def partition(
    vertices: NDArray[np.float64],
    faces: NDArray[np.uint32],
    options: _PartitionOptions,
    *,
    threads: Optional[int] = None,
    progress: _Progress = None,
) -> Tuple[Engine, dict[str, Any]]: ...
def load(
    path: str,
    *,
    repair: bool,
    weld_vertices: bool,
    drop_duplicate_faces: bool,
    orient: bool,
    cut_nonmanifold: bool,
) -> dict[str, Any]: ...
def repair(
    vertices: NDArray[np.float64],
    faces: NDArray[np.uint32],
    *,
    weld_vertices: bool,
    drop_degenerate_faces: bool,
    drop_duplicate_faces: bool,
    orient: bool,
    cut_nonmanifold: bool,
) -> dict[str, Any]: ...
def save(
    path: str,
    vertices: NDArray[np.float64],
    indices: NDArray[np.uint32],
    offsets: NDArray[np.uint32],
    face_proxy: Optional[NDArray[np.uint32]],
    *,
    ply_encoding: str,
    obj_groups: bool,
    colors: bool,
    triangles: Optional[bool],
) -> str: ...
def hausdorff(
    vertices_a: NDArray[np.float64],
    faces_a: NDArray[np.uint32],
    vertices_b: NDArray[np.float64],
    faces_b: NDArray[np.uint32],
    *,
    samples: int,
    seed: int,
    include_vertices: bool,
    sampling: str,
    upper_bound: bool,
    threads: Optional[int] = None,
) -> dict[str, Any]: ...
def distortion(
    vertices: NDArray[np.float64],
    faces: NDArray[np.uint32],
    labels: NDArray[np.uint32],
    metric: str,
    threads: Optional[int] = None,
) -> dict[str, Any]: ...
def info(vertices: NDArray[np.float64], faces: NDArray[np.uint32]) -> dict[str, Any]: ...
def triangulate(
    vertices: NDArray[np.float64], indices: NDArray[np.uint32], offsets: NDArray[np.uint32]
) -> Tuple[NDArray[np.int64], NDArray[np.int64]]: ...
def proxy_colors(ids: NDArray[np.uint32]) -> NDArray[np.uint8]: ...
def start_threads() -> int: ...
def partition_points(
    points: NDArray[np.float64],
    normals: Optional[NDArray[np.float64]],
    options: _PartitionOptions,
    *,
    neighbors: int,
    estimate_normals: bool,
    density_weights: bool,
    threads: Optional[int] = None,
    progress: _Progress = None,
) -> dict[str, Any]: ...
