"""sdfray: signed distance fields and implicit surfaces, rendered by ray sampling.

Shapes are built from primitives, operators and transforms, evaluated on numpy
arrays, traced and rendered by every tracer of the Rust core::

    >>> import sdfray as sr
    >>> shape = (sr.sphere(1.0) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2)
    >>> shape = shape - sr.cylinder(0.3, 3).rotate_x(90)
    >>> shape.exactness
    'bound'
    >>> cam = sr.Camera(position=(0, 1, -4), look_at=(0, 0, 0), fov=45)
    >>> img = sr.render(shape, cam, width=64, height=48, method="segment")
    >>> img.depth.shape, img.rgb.dtype
    ((48, 64), dtype('uint8'))

Conventions: ``f < 0`` inside; right-handed, y up; sizes are full extents;
angles are degrees; ``depth`` is the ray parameter t (``inf`` on a miss).
"""

# The package is split by concern: shapes (``_shapes``), tracing and
# rendering (``_render``), scene files (``_scene``), grids (``_grid``),
# argument checks (``_args``) and exceptions (``_errors``), over the compiled
# ``_native``. Only the names of ``__all__`` are the API.
from . import _native
from ._errors import (
    DeviceError,
    DistributedError,
    Error,
    InvalidParameterError,
    NoAdapterError,
    NonConservativeWarning,
    ParameterTypeError,
    ParseError,
    SceneError,
    SceneParseError,
    SdfIOError,
    ShapeError,
)
from ._grid import Grid, bake, load_grid
from ._render import (
    EXHAUSTED,
    HIT,
    INVALID,
    METHODS,
    MISS,
    NORMALS,
    REFINERS,
    Camera,
    Hits,
    Image,
    Image2D,
    render,
    render_2d,
    trace,
)
from . import ease
from ._scene import Scene, load
from ._shapes import (
    ORIGIN,
    X,
    Y,
    Z,
    Shape,
    blobs,
    box,
    capped_torus,
    capsule,
    circle,
    cone,
    cylinder,
    difference,
    ellipsoid,
    equilateral_triangle,
    expr,
    hex_prism,
    hexagon,
    image,
    line,
    infinite_cylinder,
    intersection,
    load_vm,
    mesh,
    octahedron,
    plane,
    outline,
    polygon,
    rectangle,
    text,
    round_box,
    rounded_x,
    rounded_rectangle,
    slab,
    transition_linear,
    transition_radial,
    sphere,
    torus,
    trapezoid,
    triangle,
    tri_prism,
    union,
    vesica,
    arc,
    cross,
    egg,
    hexagram,
    horseshoe,
    quadratic_bezier,
    rounded_cross,
    heart,
    moon,
    parallelogram,
    pie,
    regular_polygon,
    star,
)

__version__: str = _native.__version__

__all__ = [
    "EXHAUSTED",
    "INVALID",
    "HIT",
    "METHODS",
    "MISS",
    "NORMALS",
    "ORIGIN",
    "REFINERS",
    "X",
    "Y",
    "Z",
    "Camera",
    "DeviceError",
    "DistributedError",
    "Error",
    "Grid",
    "Hits",
    "Image",
    "Image2D",
    "InvalidParameterError",
    "NoAdapterError",
    "NonConservativeWarning",
    "ParameterTypeError",
    "ParseError",
    "Scene",
    "SceneError",
    "SceneParseError",
    "SdfIOError",
    "Shape",
    "ShapeError",
    "bake",
    "blobs",
    "box",
    "capped_torus",
    "capsule",
    "circle",
    "cone",
    "cylinder",
    "ease",
    "difference",
    "ellipsoid",
    "equilateral_triangle",
    "expr",
    "hex_prism",
    "hexagon",
    "image",
    "line",
    "infinite_cylinder",
    "intersection",
    "load",
    "load_grid",
    "load_vm",
    "mesh",
    "octahedron",
    "outline",
    "plane",
    "polygon",
    "rectangle",
    "text",
    "render",
    "render_2d",
    "round_box",
    "rounded_x",
    "rounded_rectangle",
    "slab",
    "transition_linear",
    "transition_radial",
    "sphere",
    "torus",
    "trapezoid",
    "triangle",
    "trace",
    "tri_prism",
    "union",
    "vesica",
    "arc",
    "cross",
    "egg",
    "horseshoe",
    "rounded_cross",
    "hexagram",
    "quadratic_bezier",
    "heart",
    "moon",
    "parallelogram",
    "pie",
    "regular_polygon",
    "star",
]


def __dir__() -> list[str]:
    """The API: the names of ``__all__`` and ``__version__``."""
    return sorted([*__all__, "__version__"])
