# Types of the compiled module (src/*.rs). Private: use the documented wrappers in vsamesh.
from typing import Any, Optional, Tuple, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Engine",
    "__version__",
    "distortion",
    "hausdorff",
    "load",
    "partition",
    "repair",
    "save",
]
__version__: str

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
    ) -> Engine: ...
    def seed(self, k: int, method: str, seed: int) -> None: ...
    def seed_faces(self, faces: list[int]) -> None: ...
    def iterate(self) -> float: ...
    def run(self, n: int) -> float: ...
    def run_to_convergence(self, tolerance: float, max_iterations: int) -> float: ...
    def run_keep_best(self, max_iterations: int, tolerance: Optional[float]) -> float: ...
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
    *,
    k: Optional[int],
    metric: str,
    seeding: str,
    seed: int,
    iterations: int,
    convergence: Optional[float],
    max_error: Optional[float],
    refine_iterations: int,
    teleport_every: int,
    teleport_max: int,
    smoothing: Optional[Tuple[float, int]],
    weights: Optional[NDArray[np.float64]],
    raise_k: bool,
    assign: str,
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
) -> dict[str, Any]: ...
def distortion(
    vertices: NDArray[np.float64],
    faces: NDArray[np.uint32],
    labels: NDArray[np.uint32],
    metric: str,
) -> dict[str, Any]: ...
