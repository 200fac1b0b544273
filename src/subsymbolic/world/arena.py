"""Arenas: walls, objects, a task area and an exploration region, read from TOML and validated.

The file format is documented in ``docs/arena-format.md``. In short (metres throughout)::

    name = "lab"
    description = "after Fig. 5 of the paper"

    [[walls]]                       # a polyline; closed = true joins the last point to the first
    points = [[0, 0], [4.5, 0], [4.5, 3.5], [0, 3.5]]
    closed = true
    colour = "#c8b99a"              # optional, for the camera: one colour or one per segment
    ir_reflectance = 0.8            # optional, for the infrared ring: 0 absorbing .. 1 white

    [[objects]]                     # a solid polygon ...
    kind = "polygon"
    name = "cabinet"
    points = [[0, 0.4], [0.5, 0.4], [0.5, 1.0], [0, 1.0]]

    [[objects]]                     # ... or a solid circle
    kind = "circle"
    name = "bin"
    centre = [0.35, 1.6]
    radius_m = 0.18

    [task_area]                     # where start and goal poses are drawn (grey area of Fig. 5)
    points = [[2.5, 0.3], [4.2, 0.3], [4.2, 1.8], [2.5, 1.8]]

    [exploration_region]            # optional; leaving it triggers the exploration reset rule
    points = [[0, 0], [4.5, 0], [4.5, 3.5], [0, 3.5]]

:func:`load_arena` accepts a shipped name (:func:`list_arenas`) or a path and turns every problem
into an :class:`~subsymbolic.errors.InputError` naming the file.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from subsymbolic.config import data_path
from subsymbolic.errors import InputError, format_validation_error
from subsymbolic.io import file_kind
from subsymbolic.world.polygons import (
    first_crossing,
    open_ring,
    point_segments_distance,
    points_in_ring,
    polygon_area,
    ray_meets_anything,
    ring_edges,
)

#: Largest absolute coordinate accepted (metres).
MAX_COORDINATE_M = 1.0e4
#: Largest number of points of one wall (a polyline), and of walls or objects in an arena.
MAX_VERTICES = 10_000
#: Largest number of vertices of one polygon (object, task area, exploration region): validating
#: a polygon compares every pair of its edges.
MAX_POLYGON_VERTICES = 1_000
#: Largest number of points of the whole arena (walls, objects, regions; a circle counts one), so
#: that validating a hostile file takes bounded time and memory.
MAX_TOTAL_VERTICES = 10_000
#: Largest arena file read (bytes): 10,000 points take a few hundred kB of TOML.
MAX_ARENA_BYTES = 4 << 20
#: Directions tried when checking that the task area is enclosed by walls.
_ENCLOSURE_RAYS = 32

#: A coordinate in metres: a TOML number (strict: neither ``"4.5"`` nor ``true``).
Coordinate = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=-MAX_COORDINATE_M, le=MAX_COORDINATE_M)
]
Point = tuple[Coordinate, Coordinate]
#: A colour channel, 0 (none) to 1 (full): a TOML number (strict, as coordinates).
Channel = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0.0, le=1.0)]
#: An RGB colour; in TOML ``[r, g, b]`` in 0..1 or a ``"#rrggbb"`` string.
Colour = tuple[Channel, Channel, Channel]
#: Fraction of infrared light a surface returns, 0 (absorbing) to 1 (the sensors' white target).
Reflectance = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0.0, le=1.0)]
#: Colour of a surface that names none: a light grey, like the lab's chipboard panels.
DEFAULT_COLOUR: tuple[float, float, float] = (0.6, 0.6, 0.6)
#: Infrared reflectance of a surface that names none: the sensors' calibration target.
DEFAULT_IR_REFLECTANCE = 1.0
_HEX_COLOUR = re.compile(r"#([0-9a-fA-F]{6})")


def _hex_to_rgb(value: Any) -> Any:
    """``"#rrggbb"`` -> ``[r, g, b]`` in 0..1; anything else unchanged (validated later)."""
    if isinstance(value, str):
        m = _HEX_COLOUR.fullmatch(value.strip())
        if m is None:
            raise _error("colour", f"colour {value!r} is not '#rrggbb' or [r, g, b] in 0..1")
        h = m.group(1)
        return [int(h[k : k + 2], 16) / 255.0 for k in (0, 2, 4)]
    return value


def _colours_before(value: Any) -> Any:
    """One colour or a list of them (hex strings or ``[r, g, b]``) as a list of colours."""
    if isinstance(value, list | tuple) and any(isinstance(v, str | list | tuple) for v in value):
        return [_hex_to_rgb(v) for v in value]
    return value if value is None else [_hex_to_rgb(value)]


def _numbers_before(value: Any) -> Any:
    """One number or a list of them as a list."""
    return value if value is None or isinstance(value, list | tuple) else [value]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _error(kind: str, message: str) -> PydanticCustomError:
    return PydanticCustomError(kind, message)


def _check_simple_polygon(points: tuple[Point, ...]) -> tuple[Point, ...]:
    ring = open_ring(points)
    if len(ring) < 3:
        raise _error("polygon", "a polygon needs at least 3 distinct points")
    if len(ring) > MAX_POLYGON_VERTICES:
        raise _error("polygon", f"a polygon may have at most {MAX_POLYGON_VERTICES} points")
    if np.any(np.all(ring == np.roll(ring, -1, axis=0), axis=1)):
        raise _error("polygon", "a polygon has two consecutive identical points")
    edges = ring_edges(ring)
    n = len(edges)
    if n > 3:
        bad = first_crossing(edges, edges, ring_edges=True)
        if bad is not None:
            i, j = bad
            raise _error(
                "polygon",
                f"the polygon crosses itself (edge {i} meets edge {j}); give its points in order "
                "around the boundary",
            )
    if abs(polygon_area(ring)) < 1e-9:
        raise _error("polygon", "the polygon has zero area (its points are collinear)")
    return points


class Wall(_Model):
    """A wall: a polyline of two or more points (a closed one joins its last point to its first).

    ``colour`` and ``ir_reflectance`` give its appearance: one value for the whole wall or a list
    with one value per segment (in order; a closed wall's last segment joins the last point to the
    first).
    """

    points: tuple[Point, ...] = Field(min_length=2, max_length=MAX_POLYGON_VERTICES)
    closed: bool = False
    name: str = ""
    #: One colour for the whole wall (a single entry) or one per segment.
    colour: tuple[Colour, ...] | None = Field(None, max_length=MAX_VERTICES)
    #: One reflectance for the whole wall (a single entry) or one per segment.
    ir_reflectance: tuple[Reflectance, ...] | None = Field(None, max_length=MAX_VERTICES)

    @field_validator("colour", mode="before")
    @classmethod
    def _colours(cls, value: Any) -> Any:
        return _colours_before(value)

    @field_validator("ir_reflectance", mode="before")
    @classmethod
    def _numbers(cls, value: Any) -> Any:
        return _numbers_before(value)

    @model_validator(mode="after")
    def _per_segment(self) -> Wall:
        n = len(self.points) - 1 + int(self.closed and self.points[0] != self.points[-1])
        for what, value in (("colour", self.colour), ("ir_reflectance", self.ir_reflectance)):
            if value is not None and len(value) not in (1, n):
                raise _error(
                    "wall",
                    f"{what} lists {len(value)} values but the wall has {n} segment"
                    f"{'s' if n != 1 else ''}; give one value or one per segment",
                )
        return self

    def segment_looks(self) -> np.ndarray:
        """``(n, 4)`` float64 per segment: ``r, g, b, ir_reflectance``."""
        n = len(self.segment_array())
        looks = np.empty((n, 4), dtype=np.float64)
        colour = self.colour if self.colour is not None else DEFAULT_COLOUR
        looks[:, :3] = np.asarray(colour, dtype=np.float64).reshape(-1, 3)
        ir = self.ir_reflectance if self.ir_reflectance is not None else DEFAULT_IR_REFLECTANCE
        looks[:, 3] = np.asarray(ir, dtype=np.float64).reshape(-1)
        return looks

    @field_validator("points")
    @classmethod
    def _distinct(cls, points: tuple[Point, ...]) -> tuple[Point, ...]:
        arr = np.asarray(points, dtype=np.float64)
        if np.any(np.all(arr[1:] == arr[:-1], axis=1)):
            raise _error("wall", "a wall has two consecutive identical points")
        return points

    def segment_array(self) -> np.ndarray:
        """The wall's segments as ``(n, 4)``: ``ax, ay, bx, by``."""
        arr = np.asarray(self.points, dtype=np.float64)
        if self.closed and not np.array_equal(arr[0], arr[-1]):
            arr = np.vstack([arr, arr[:1]])
        return np.hstack([arr[:-1], arr[1:]])


class _Solid(_Model):
    """What both kinds of object share: one colour (a ``#rrggbb`` string or ``[r, g, b]``) and
    one infrared reflectance for the whole object (the fields are declared by each kind, so
    their order in a written arena stays the kind's own)."""

    if TYPE_CHECKING:
        colour: Colour | None
        ir_reflectance: Reflectance | None

    @field_validator("colour", mode="before", check_fields=False)
    @classmethod
    def _hex(cls, value: Any) -> Any:
        return _hex_to_rgb(value)

    def look(self) -> tuple[float, float, float, float]:
        """``r, g, b, ir_reflectance`` of the whole object."""
        return _look(self.colour, self.ir_reflectance)


class _Outline(_Model):
    """What a polygonal object and a region share: ``points``, a simple polygon (the field is
    declared by each, so their order in a written arena stays their own)."""

    if TYPE_CHECKING:
        points: tuple[Point, ...]

    @field_validator("points", check_fields=False)
    @classmethod
    def _simple(cls, points: tuple[Point, ...]) -> tuple[Point, ...]:
        return _check_simple_polygon(points)

    def ring(self) -> np.ndarray:
        """The outline as an open ``(n, 2)`` vertex array."""
        return open_ring(self.points)


class PolygonObject(_Solid, _Outline):
    """A solid object with a polygonal outline (a simple polygon of at least three points)."""

    kind: Literal["polygon"]
    name: str = ""
    points: tuple[Point, ...] = Field(min_length=3, max_length=MAX_POLYGON_VERTICES)
    colour: Colour | None = None
    ir_reflectance: Reflectance | None = None


class CircleObject(_Solid):
    """A solid circular object (a bin, a pillar)."""

    kind: Literal["circle"]
    name: str = ""
    centre: Point
    radius_m: float = Field(gt=0, le=MAX_COORDINATE_M, allow_inf_nan=False, strict=True)
    colour: Colour | None = None
    ir_reflectance: Reflectance | None = None


def _look(
    colour: tuple[float, float, float] | None, ir: float | None
) -> tuple[float, float, float, float]:
    r, g, b = colour if colour is not None else DEFAULT_COLOUR
    return (r, g, b, DEFAULT_IR_REFLECTANCE if ir is None else ir)


ArenaObject = Annotated[PolygonObject | CircleObject, Field(discriminator="kind")]


class Region(_Outline):
    """A simple polygon of at least three points."""

    points: tuple[Point, ...] = Field(min_length=3, max_length=MAX_POLYGON_VERTICES)


def _raw_point_count(item: Any, many: bool = False) -> int:
    """Points in an unvalidated wall, object or region (a list of them with ``many``); 1 for an
    entry without a list of points (a circle), 0 for anything malformed."""
    if many:
        return sum(_raw_point_count(i) for i in item) if isinstance(item, list | tuple) else 0
    if not isinstance(item, dict):
        return 0
    points = item.get("points")
    return len(points) if isinstance(points, list | tuple) else 1


def _object_label(i: int, obj: PolygonObject | CircleObject) -> str:
    return f"object {i}" + (f" ({obj.name!r})" if obj.name else "")


class Arena(_Model):
    """A validated arena (see ``docs/arena-format.md``).

    Walls are polylines, objects are solid polygons or circles; everything has zero-thickness,
    reflecting surfaces. ``task_area`` must lie in free space enclosed by walls;
    ``exploration_region`` (default: the bounding box of walls and objects) must contain it.

    Examples
    --------
    >>> arena = Arena.model_validate({
    ...     "walls": [{"points": [[0, 0], [3, 0], [3, 2], [0, 2]], "closed": True}],
    ...     "task_area": {"points": [[1, 0.5], [2, 0.5], [2, 1.5], [1, 1.5]]},
    ... })
    >>> arena.segments().shape, arena.bounds()
    ((4, 4), (0.0, 0.0, 3.0, 2.0))
    """

    name: str = Field("", max_length=200)
    description: str = Field("", max_length=10_000)
    walls: tuple[Wall, ...] = Field(min_length=1, max_length=MAX_VERTICES)
    objects: tuple[ArenaObject, ...] = Field((), max_length=MAX_VERTICES)
    task_area: Region
    exploration_region: Region | None = None

    _source: str | None = PrivateAttr(None)

    @model_validator(mode="before")
    @classmethod
    def _size_budget(cls, data: Any) -> Any:
        """Refuse an arena too large to validate in bounded time and memory, before any geometry."""
        if isinstance(data, dict):
            total = sum(_raw_point_count(data.get(k), many=True) for k in ("walls", "objects"))
            total += sum(_raw_point_count(data.get(k)) for k in ("task_area", "exploration_region"))
            if total > MAX_TOTAL_VERTICES:
                raise ValueError(
                    f"the arena has {total} points in all, more than the limit of "
                    f"{MAX_TOTAL_VERTICES}"
                )
        return data

    @field_validator("task_area")
    @classmethod
    def _task_area_in_free_space(cls, area: Region, info: ValidationInfo) -> Region:
        walls = info.data.get("walls")
        objects = info.data.get("objects")
        if walls is None or objects is None:
            return area  # the walls or objects are invalid; reported on their own
        ring = area.ring()
        edges = ring_edges(ring)
        for wi, wall in enumerate(walls):
            segs = wall.segment_array()
            if first_crossing(edges, segs) is not None or points_in_ring(segs[:, :2], ring).any():
                label = f"wall {wi}" + (f" ({wall.name!r})" if wall.name else "")
                raise _error("task_area", f"the task area must lie in free space but {label} "
                             "crosses or lies inside it")
        for oi, obj in enumerate(objects):
            label = _object_label(oi, obj)
            if isinstance(obj, PolygonObject):
                oring = obj.ring()
                overlap = bool(
                    first_crossing(edges, ring_edges(oring)) is not None
                    or points_in_ring(oring[:1], ring).any()
                    or points_in_ring(ring[:1], oring).any()
                )
            else:
                centre = np.asarray([obj.centre], dtype=np.float64)
                overlap = bool(
                    points_in_ring(centre, ring)[0]
                    or point_segments_distance(centre, edges).min() < obj.radius_m
                )
            if overlap:
                raise _error("task_area", f"the task area must lie in free space but {label} "
                             "overlaps it")
        segs = _arena_segments(walls, objects)
        circles = _arena_circles(objects)
        angles = np.linspace(0.0, 2 * math.pi, _ENCLOSURE_RAYS, endpoint=False)
        for vx, vy in ring:
            for a in angles:
                if not ray_meets_anything(vx, vy, math.cos(a), math.sin(a), segs, circles):
                    raise _error(
                        "task_area",
                        "the task area must lie inside the walls, but a ray from its corner "
                        f"({vx:g}, {vy:g}) towards {math.degrees(a):g} deg meets no wall",
                    )
        return area

    @field_validator("exploration_region")
    @classmethod
    def _contains_task_area(cls, region: Region | None, info: ValidationInfo) -> Region | None:
        area = info.data.get("task_area")
        if region is None or area is None:
            return region
        ring = region.ring()
        task = area.ring()
        if (
            not points_in_ring(task, ring).all()
            or first_crossing(ring_edges(task), ring_edges(ring)) is not None
        ):
            raise _error("exploration_region", "the exploration region must contain the task area")
        return region

    # ---------------------------------------------------------------------------------------

    @property
    def source(self) -> str | None:
        """The file this arena was read from, if any."""
        return self._source

    def segments(self) -> np.ndarray:
        """All reflecting segments (walls, then polygon-object edges) as ``(M, 4)`` float64."""
        return _arena_segments(self.walls, self.objects)

    def circles(self) -> np.ndarray:
        """All circular objects as ``(K, 3)`` float64: ``cx, cy, radius``."""
        return _arena_circles(self.objects)

    def segment_looks(self) -> np.ndarray:
        """``(M, 4)`` float64, ``r, g, b, ir_reflectance`` of each row of :meth:`segments`."""
        parts = [w.segment_looks() for w in self.walls]
        parts += [
            np.tile(np.asarray(o.look(), dtype=np.float64), (len(o.ring()), 1))
            for o in self.objects
            if isinstance(o, PolygonObject)
        ]
        return np.ascontiguousarray(np.vstack(parts), dtype=np.float64)

    def circle_looks(self) -> np.ndarray:
        """``(K, 4)`` float64, ``r, g, b, ir_reflectance`` of each row of :meth:`circles`."""
        rows = [o.look() for o in self.objects if isinstance(o, CircleObject)]
        return np.asarray(rows, dtype=np.float64).reshape(-1, 4)

    def object_polygons(self) -> list[np.ndarray]:
        """The outline of every polygon object, each an open ``(n, 2)`` array."""
        return [o.ring() for o in self.objects if isinstance(o, PolygonObject)]

    def task_polygon(self) -> np.ndarray:
        """The task area as an open ``(n, 2)`` vertex array."""
        return self.task_area.ring()

    def exploration_polygon(self) -> np.ndarray:
        """The exploration region as an open ``(n, 2)`` array (default: the bounding box)."""
        if self.exploration_region is not None:
            return self.exploration_region.ring()
        x0, y0, x1, y1 = self.bounds()
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of walls and objects."""
        segs = self.segments()
        xs = [segs[:, 0], segs[:, 2]]
        ys = [segs[:, 1], segs[:, 3]]
        circ = self.circles()
        if len(circ):
            xs += [circ[:, 0] - circ[:, 2], circ[:, 0] + circ[:, 2]]
            ys += [circ[:, 1] - circ[:, 2], circ[:, 1] + circ[:, 2]]
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        return float(x.min()), float(y.min()), float(x.max()), float(y.max())


def _arena_segments(walls: tuple[Wall, ...], objects: tuple[Any, ...]) -> np.ndarray:
    parts = [w.segment_array() for w in walls]
    parts += [ring_edges(o.ring()) for o in objects if isinstance(o, PolygonObject)]
    return np.ascontiguousarray(np.vstack(parts), dtype=np.float64)


def _arena_circles(objects: tuple[Any, ...]) -> np.ndarray:
    rows = [(o.centre[0], o.centre[1], o.radius_m) for o in objects if isinstance(o, CircleObject)]
    return np.asarray(rows, dtype=np.float64).reshape(-1, 3)


# -------------------------------------------------------------------------------------------
# Loading
# -------------------------------------------------------------------------------------------


def list_arenas() -> list[str]:
    """Names of the arenas shipped with the package.

    Examples
    --------
    >>> "lab" in list_arenas()
    True
    """
    folder = data_path("arenas")
    return sorted(p.stem for p in folder.glob("*.toml"))


def _resolve(name_or_path: str | os.PathLike[str]) -> Path:
    if isinstance(name_or_path, os.PathLike):
        return Path(name_or_path)
    text = str(name_or_path)
    if not text.strip():
        raise InputError("the arena name is empty; give a shipped name or a .toml file", "arena")
    looks_like_path = (
        os.sep in text or (os.altsep is not None and os.altsep in text) or text.endswith(".toml")
    )
    if looks_like_path:
        return Path(text)
    candidate = data_path("arenas", text + ".toml")
    with contextlib.suppress(InputError):  # e.g. a name too long for a file name: unknown
        if file_kind(candidate) == "file":
            return candidate
        if file_kind(text) == "file":
            return Path(text)
    shipped = ", ".join(list_arenas()) or "none"
    raise InputError(
        f"unknown arena {text!r}; shipped arenas are: {shipped} (or give a path to a .toml file)",
        "arena",
    )


def arena_from_dict(data: dict[str, Any], source: str | os.PathLike[str] | None = None) -> Arena:
    """Validate an arena tree; problems become :class:`InputError` naming ``source``.

    Examples
    --------
    >>> arena_from_dict({"walls": []}, "mine.toml")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    subsymbolic.errors.InputError: mine.toml: invalid arena: walls: ...
    """
    try:
        arena = Arena.model_validate(data)
    except ValidationError as e:
        raise InputError(f"invalid arena: {format_validation_error(e)}", source) from None
    if not arena.name and source is not None:
        arena = arena.model_copy(update={"name": Path(source).stem})
    arena._source = None if source is None else str(source)
    return arena


def load_arena(name_or_path: str | os.PathLike[str]) -> Arena:
    """Load an arena by shipped name (``"lab"``, ``"office"``) or from a TOML file.

    Raises
    ------
    InputError
        Unknown name, missing or unreadable file, malformed TOML or an invalid arena; the message
        names the file and the problem.

    Examples
    --------
    >>> arena = load_arena("lab")
    >>> arena.name, len(arena.objects) > 0
    ('lab', True)
    """
    from subsymbolic.io import read_toml

    path = _resolve(name_or_path)
    data = read_toml(path, max_bytes=MAX_ARENA_BYTES)  # refused before a costly parse
    return arena_from_dict(data, path)
