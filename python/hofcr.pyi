"""Hierarchical higher-order face cluster radiosity: Python bindings of `hofcr`.

`bake(scene, **options)` solves a scene as `hofcr bake SCENE` does (docs/CLI.md), with the
options of `bake` as keywords (`--link-error 1e-4` is `link_error=1e-4`; defaults are the
command line's) and returns a `BakeResult`.
"""

import os
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Basis = Literal["constant", "linear", "bilinear", "quadratic", "cubic"]

class HofcrError(RuntimeError):
    """Bad input (a file, a scene, an option) or a failed solve. The message is the
    one-line message `hofcr` prints after `error: ` (a setting named by its flag:
    `invalid option: --link-error must be a finite number > 0, got -1`)."""

class BakeResult:
    """A solved scene. The arrays have one row per input vertex, in the row order of the
    per-vertex CSV of `hofcr bake` (docs/CLI.md); a vertex no face uses has its position
    and zeros elsewhere."""

    positions: npt.NDArray[np.float64]
    """(V, 3) world positions (the CSV's x, y, z)."""
    normals: npt.NDArray[np.float64]
    """(V, 3) area-weighted vertex normals (nx, ny, nz)."""
    irradiance: npt.NDArray[np.float64]
    """(V, 3) RGB vertex irradiance in W/m² (irr_*); gathered with `final_gather`."""
    radiosity: npt.NDArray[np.float64]
    """(V, 3) RGB radiosity e + ρ·irr in W/m² (rad_*)."""
    irradiance_std_error: Optional[npt.NDArray[np.float64]]
    """(V, 3) the final gather's stated standard error (irr_se_*); None without a gather."""
    vertex_ids: npt.NDArray[np.int64]
    """(V,) the vertex's index in its object's vertex list (the CSV's `vertex`)."""
    object_ids: npt.NDArray[np.int64]
    """(V,) index into `object_names` of the vertex's object."""
    object_names: List[str]
    """The objects' names, the CSV's `object` column (`statue#1`, `emitter`, ...)."""
    stats: Dict[str, Any]
    """The statistics, with the keys of `hofcr bake --stats` (docs/CLI.md)."""

    def irradiance_at(
        self, points: npt.ArrayLike, normals: npt.ArrayLike
    ) -> npt.NDArray[np.float64]:
        """E(x, n) from the solved map: for each of the K points, the irradiance about its
        normal at the nearest surface point, as `--probes` measures it. (K, 3) arrays in
        (normals need not be unit), a (K, 3) RGB array out (W/m²). The map's value, not the
        final gather's."""
        ...

IterationReport = Dict[str, Union[int, float]]
"""`iteration` (from 1), `unshot_power` (W), `residual`, `elements`, `leaves`, `links`,
`rays`, `seconds`: the numbers of the CLI's per-iteration log line."""

def bake(
    scene: Union[str, "os.PathLike[str]"],
    *,
    radiosity_basis: Basis = "constant",
    irradiance_basis: Basis = "linear",
    solver: Literal["shoot", "gather", "dense"] = "shoot",
    link_error: float = 1e-3,
    tolerance: float = 1e-3,
    max_iterations: Optional[int] = None,
    visibility: Literal["exact", "multires"] = "exact",
    threads: Optional[int] = None,
    min_area: float = 1e-6,
    max_depth: int = 8,
    max_elements: Optional[int] = None,
    kappa: float = 1.0,
    cluster_weights: Union[None, str, Sequence[float], Tuple[float, float, float]] = None,
    emitter_estimate: Literal["energy", "mean"] = "energy",
    cluster_normal: Literal["sum", "unit"] = "sum",
    self_transfer: Literal["rays", "midpoint", "upper"] = "rays",
    half_space_push: Literal["on", "off"] = "on",
    directional: Literal["vector", "fluence", "harmonics", "hybrid"] = "hybrid",
    emitter_variation: Literal["on", "off"] = "on",
    unfilled_near: Literal["refine", "accept"] = "refine",
    node_plane: Literal["outline", "emitter", "box"] = "outline",
    harmonic_push: Literal["power", "basis"] = "power",
    link_radiosity: Literal["leaves", "element"] = "leaves",
    link_cubature: Literal["equal", "receiver"] = "equal",
    paper_literal: bool = False,
    final_gather: Literal["off", "direct", "full"] = "off",
    gather_error: float = 0.02,
    gather_bounces: int = 1,
    gather_cache: float = 0.2,
    on_iteration: Optional[Callable[[IterationReport], object]] = None,
) -> BakeResult:
    """Solve `scene` (a .obj/.ply/.toml/.gltf/.glb/.hfc path or `builtin:NAME[:TRIANGLES]`)
    with the options of `hofcr bake` as keywords. The GIL is released while the scene
    loads and solves; `on_iteration(report)` is called after every iteration (it takes the
    GIL for the call); an exception it raises stops the solve and propagates. An unknown
    keyword raises TypeError; a bad value or input raises HofcrError with the CLI's
    one-line message."""
    ...
