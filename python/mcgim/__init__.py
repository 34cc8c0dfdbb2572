"""Multi-chart geometry images (Sander et al. 2003) from Python.

Meshes and MCGIMs go in and out as NumPy arrays: load or make a mesh, build its MCGIM (every option of
``mcgim build``), read and write MCGIM files (.exr, or the compact .mcz), reconstruct the triangle mesh,
measure it against a mesh, and render it headless with the Vulkan engine.

Arrays the objects hold (``Mesh.vertices``, ``GeometryImage.positions``, ...) are read-only views onto the
C++ storage; copy them (``np.array(a)``) to edit. Every refusal raises a subclass of :class:`mcgim.Error`
whose message is the one line the command line prints after ``mcgim:``.
"""

import operator as _operator
import os as _os

from . import _mcgim
from ._mcgim import (
    BudgetError,
    Error,
    FileError,
    GeometryImage,
    InputError,
    InternalError,
    Mesh,
    TopologyError,
    UsageError,
    VulkanError,
    active_threads,
    load_mesh,
    set_threads,
)

__version__ = _mcgim.__version__

__all__ = [
    "BudgetError",
    "Error",
    "FileError",
    "GeometryImage",
    "InputError",
    "InternalError",
    "Mesh",
    "TopologyError",
    "UsageError",
    "VulkanError",
    "active_threads",
    "build",
    "compare",
    "load_mesh",
    "read",
    "reconstruct",
    "render",
    "set_threads",
    "watertightness",
    "write",
]

_BUILD_DEFAULTS = _mcgim._build_option_defaults()

#: The keywords of :func:`build` that set builder options: the flags of ``mcgim build`` with dashes as
#: underscores (``lambda_`` for ``--lambda``).
BUILD_OPTIONS = (
    "budget",
    "charts",
    "close_holes",
    "seed",
    "seeds",
    "lambda_",
    "no_smooth_boundaries",
    "no_grow_charts",
    "grow_stretch_loss",
    "no_optimize",
    "optimize_outer",
    "optimize_inner",
    "smoothness",
    "regularize",
    "levels",
    "level_tries",
)


def _is_mcgim_path(path):
    return _os.fsdecode(path).lower().endswith((".exr", ".mcz"))


def _mesh_of(mesh):
    if isinstance(mesh, Mesh):
        return mesh
    if isinstance(mesh, (str, bytes, _os.PathLike)):
        return load_mesh(mesh)
    raise TypeError("expected an mcgim.Mesh or a mesh file path, got " + type(mesh).__name__)


def _surface_of(surface):
    if isinstance(surface, (Mesh, GeometryImage)):
        return surface
    if isinstance(surface, (list, tuple)) and surface and isinstance(surface[0], GeometryImage):
        return surface[0]
    if isinstance(surface, (str, bytes, _os.PathLike)):
        return read(surface)[0] if _is_mcgim_path(surface) else load_mesh(surface)
    raise TypeError("expected an mcgim.Mesh, an mcgim.GeometryImage or a file path, got " + type(surface).__name__)


def build(
    mesh,
    *,
    budget=_BUILD_DEFAULTS["budget"],
    charts=_BUILD_DEFAULTS["charts"],
    close_holes=_BUILD_DEFAULTS["close_holes"],
    seed=_BUILD_DEFAULTS["seed"],
    seeds=_BUILD_DEFAULTS["seeds"],
    lambda_=_BUILD_DEFAULTS["lambda_"],
    no_smooth_boundaries=False,
    no_grow_charts=False,
    grow_stretch_loss=_BUILD_DEFAULTS["grow_stretch_loss"],
    no_optimize=False,
    optimize_outer=_BUILD_DEFAULTS["optimize_outer"],
    optimize_inner=_BUILD_DEFAULTS["optimize_inner"],
    smoothness=_BUILD_DEFAULTS["smoothness"],
    regularize=_BUILD_DEFAULTS["regularize"],
    levels=0,
    level_tries=_BUILD_DEFAULTS["level_tries"],
    up=None,
    metric_samples=1_000_000,
    progress=None,
):
    """Builds the MCGIM chain of ``mesh`` (an :class:`mcgim.Mesh` or a mesh file path).

    The keywords are the options of ``mcgim build`` with its defaults and ranges (``levels=0``: levels until the
    coarsest has about 1,000 defined samples; ``levels=1``: one image). ``up`` records the model's up axis
    ("+x" ... "-z") in every level for :func:`render`; ``charts="auto"`` chooses the count for the budget (the
    counts tried are the report's ``build["chart_count_tries"]``). ``metric_samples`` samples per surface measure level 0
    against the mesh (0: no ``quality``). ``progress``, when given, is called as ``progress(stage, fraction)``.
    The GIL is released while the builder runs.

    Returns ``(levels, report)``: a list of :class:`GeometryImage`, finest first, and a dict with the keys of
    ``mcgim build --json`` that name no file: ``build``, ``levels``, ``watertight``, ``quality``.
    Raises :class:`mcgim.UsageError` for an option out of range, :class:`mcgim.BudgetError` when the budget is too
    small (``smallest_budget`` names the one that fits when found), :class:`mcgim.InputError` for a bad mesh.
    """
    options = {
        "budget": budget,
        "charts": charts,
        "close_holes": close_holes,
        "seed": seed,
        "seeds": seeds,
        "lambda_": lambda_,
        "no_smooth_boundaries": bool(no_smooth_boundaries),
        "no_grow_charts": bool(no_grow_charts),
        "grow_stretch_loss": grow_stretch_loss,
        "no_optimize": bool(no_optimize),
        "optimize_outer": optimize_outer,
        "optimize_inner": optimize_inner,
        "smoothness": smoothness,
        "regularize": regularize,
        "levels": levels,
        "level_tries": level_tries,
    }
    if metric_samples < 0:
        raise UsageError("metric_samples must not be negative")
    return _mcgim._build(_mesh_of(mesh), options, up, int(metric_samples), progress)


def read(path):
    """The levels of the MCGIM file at ``path`` (.exr or .mcz, recognised by content), finest first."""
    return _mcgim._read(path)


def write(images, path, *, bits=None, reference=None, max_loss=0.5, metric_samples=1_000_000, seams=False,
          zstd_level=19):
    """Writes ``images`` (a :class:`GeometryImage` or a list of levels, finest first) to ``path`` atomically.

    The extension picks the format: ``.exr`` (OpenEXR, exact) or ``.mcz`` (compact, quantized). For .mcz, as
    ``mcgim encode``: ``bits`` per coordinate, else an image's own quantization, else the fewest bits within
    ``max_loss`` dB of geometry PSNR against ``reference`` (an :class:`mcgim.Mesh`, measured with
    ``metric_samples`` samples); ``seams`` predicts chart boundary samples by their zippered twins;
    ``zstd_level`` in 1..22.
    """
    _mcgim._write(images, path, bits=bits, reference=reference, max_loss=max_loss, metric_samples=metric_samples,
                  seams=seams, zstd_level=zstd_level)


def reconstruct(image, *, weld=False, return_samples=False):
    """The §3 triangle mesh of ``image``: ``(vertices, faces, normals)``.

    ``vertices`` (n, 3) float64, ``faces`` (m, 3) uint32 indexing them, ``normals`` (n, 3) float64, the §3 unit
    normal of each vertex's sample (zero where degenerate). ``weld=False``: one vertex per defined sample;
    ``weld=True``: one per distinct position, degenerate and duplicate triangles dropped. ``return_samples``
    adds the (n,) uint32 sample index (y * width + x) of each vertex.
    """
    vertices, faces, normals, samples = _mcgim._reconstruct(image, bool(weld))
    return (vertices, faces, normals, samples) if return_samples else (vertices, faces, normals)


def compare(reference, approx, *, samples=1_000_000, seed=1):
    """Surface distances and PSNRs of ``approx`` against ``reference``, the dict of ``mcgim compare --json``.

    Each argument is an :class:`mcgim.Mesh`, a :class:`GeometryImage` (its reconstruction with its §3 normals),
    a list of levels (level 0) or a file path. ``samples`` area-uniform samples per surface (1000 .. 2^30).
    PSNRs are in dB, None for an exact match. The GIL is released while it measures.
    """
    return _mcgim._compare(_surface_of(reference), _surface_of(approx), int(samples), int(seed))


def watertightness(image, mesh):
    """Whether ``image``'s welded reconstruction is manifold with ``mesh``'s topology.

    Returns a dict: ``watertight``, ``reason`` (empty when watertight), ``nonmanifold_edges``,
    ``nonmanifold_vertices``, ``boundary_edges`` and ``mesh`` (statistics of the welded reconstruction).
    """
    return _mcgim._watertightness(_surface_of(image), _mesh_of(mesh))


def render(images, *, width=1024, height=768, mode="shaded", view=(30.0, 20.0), up=None, fov=40.0, zoom=1.0,
           level=0, pixel_error=1.0, supersample=1, texture=None, filter="anisotropic", device=None,
           validation=False, return_info=False):
    """Renders ``images`` (a :class:`GeometryImage`, a list of levels or an MCGIM file path) headless.

    The keywords are the flags of ``mcgim render``: ``mode`` shaded | charts | normals | wireframe | seams |
    texture | texture-unlit, ``view`` (yaw, pitch) in degrees about ``up`` (default: the axis the image records,
    else "+y"), ``level`` a level number or "auto" (the coarsest within ``pixel_error`` pixels), ``texture`` a
    path or an (h, w, 4) uint8 array of the MCGIM's k× texture, ``device`` a Vulkan device name substring.
    With ``validation`` the Vulkan validation layers are on and any message they report raises
    :class:`mcgim.VulkanError`. The GIL is released while the engine works.

    Returns an (height, width, 4) uint8 RGBA array, row 0 at the top; with ``return_info``,
    ``(pixels, {"device": ..., "level": ...})``.
    """
    if isinstance(images, (str, bytes, _os.PathLike)):
        images = read(images)
    if isinstance(level, str) and level == "auto":
        level = _mcgim._AUTO_LEVEL
    else:
        try:
            level = _operator.index(level)
        except TypeError:
            level = -2
        if level < 0:
            raise UsageError("level must be a level number (0: the finest) or 'auto'")
    yaw, pitch = view
    pixels, info = _mcgim._render(images, int(width), int(height), mode, float(yaw), float(pitch), up, float(fov),
                                  float(zoom), level, float(pixel_error), int(supersample), texture, filter,
                                  device or "", bool(validation))
    return (pixels, info) if return_info else pixels
