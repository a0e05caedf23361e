"""Physical values in cell-file tables: quantities with units, positions, times and poses.

Robots, grippers and locations all write their lengths, angles and times the same way (a number
with a unit, see :mod:`coldc.cellfiles.quantities`) and their poses as ``xyz`` with ``rpy`` or
``quat``; these readers report a mistake in any of them where it was written and give None for it,
so the cell reader carries on.
"""

from __future__ import annotations

import math

from coldc.cellfiles.quantities import Dimension, QuantityError, example, parse_quantity
from coldc.cellfiles.tomlsource import TableReader
from coldrt.cell.cell import Pose
from coldrt.limits import MAX_KILOGRAMS, MAX_METRES, MAX_METRES_PER_SECOND, MAX_RADIANS, MAX_SECONDS

QUATERNION_TOLERANCE = 1e-3
"""A written quaternion whose norm is this close to 1 is normalised (people type 0.7071); a larger
deviation is an error rather than a silent change."""

POSE_KEYS = ("xyz", "rpy", "quat")

LARGEST: dict[Dimension, tuple[float, str]] = {
    Dimension.TIME: (MAX_SECONDS, "s"),
    Dimension.LENGTH: (MAX_METRES, "m"),
    Dimension.ANGLE: (MAX_RADIANS, "rad"),
    Dimension.MASS: (MAX_KILOGRAMS, "kg"),
    Dimension.SPEED: (MAX_METRES_PER_SECOND, "m/s"),
}
"""The largest magnitude of each dimension (:mod:`coldrt.limits`), in the base unit it is converted to."""


def read_quantity(table: TableReader, key: str, dimension: Dimension, count: int = 1,
                  required: bool = False, bare_number_ok: bool = False) -> tuple[float, ...] | None:
    """A quantity written ``"400 0 200 mm"``; a bare number only where ``bare_number_ok`` (SI base unit)."""
    accepts = (str, int, float) if bare_number_ok and count == 1 else (str,)
    wanted = f"a {dimension.value} such as \"{example(dimension, count)}\""
    if accepts != (str,):
        wanted += f" or a plain number of {'seconds' if dimension is Dimension.TIME else 'kilograms'}"
    value = table.value(key, accepts, wanted, required)
    if value is None:
        return None
    path = table.path + (key,)
    if isinstance(value, str):
        try:
            values = parse_quantity(value, dimension, count)
        except QuantityError as exc:
            table.error(exc.message, table.document.text_span(path, exc.start, exc.end))
            return None
    else:
        values = (float(value),)  # parse_toml has refused NaN, infinities and integers beyond 64 bits
    largest, unit = LARGEST[dimension]
    if any(abs(number) > largest for number in values):
        table.error(f"'{key}' is beyond the largest {dimension.value} a cell may give ({largest:g} {unit}, "
                    f"docs/limits.md)", table.span(key))
        return None
    return values


def read_vector(table: TableReader, key: str, dimension: Dimension,
                required: bool = False) -> tuple[float, float, float] | None:
    """Three quantities of one dimension, such as a position ``"400 0 200 mm"``."""
    values = read_quantity(table, key, dimension, count=3, required=required)
    if values is None:
        return None
    x, y, z = values
    return x, y, z


def read_time(table: TableReader, key: str, required: bool = False) -> float | None:
    """A time in seconds that is not negative; a bare number is seconds."""
    values = read_quantity(table, key, Dimension.TIME, required=required, bare_number_ok=True)
    if values is None:
        return None
    if values[0] < 0:
        table.error(f"'{key}' must not be negative", table.span(key))
        return None
    return values[0]


def read_pose(table: TableReader | None) -> Pose | None:
    """A pose table: ``xyz`` and at most one of ``rpy`` (fixed-axis angles) and ``quat`` (w, x, y, z)."""
    if table is None:
        return None
    table.check_keys(POSE_KEYS)
    xyz = read_vector(table, "xyz", Dimension.LENGTH, required=True)
    rpy = read_vector(table, "rpy", Dimension.ANGLE)
    quat = _read_quaternion(table)
    if table.has("rpy") and table.has("quat"):
        table.error(f"{table.label} gives both 'rpy' and 'quat'; keep one", table.key_span("quat"))
    if xyz is None:
        return None
    if rpy is not None:
        return Pose(xyz, rpy_to_quaternion(*rpy))
    return Pose(xyz, quat) if quat is not None else Pose(xyz)


def _read_quaternion(table: TableReader) -> tuple[float, float, float, float] | None:
    values = table.array("quat")
    if values is None:
        return None
    if len(values) != 4 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        table.error("'quat' must be four numbers [w, x, y, z]", table.span("quat"))
        return None
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        table.error(f"'quat' is not a unit quaternion (its norm is {norm:.4g})", table.span("quat"))
        return None
    w, x, y, z = (float(v) / norm for v in values)
    return (w, x, y, z)


def rpy_to_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Roll about x, then pitch about y, then yaw about z (fixed axes, as URDF and RobotStudio use).

    Components are rounded to 12 decimals so that e.g. 180° gives exactly 0 and 1, not 6e-17; the
    sign is chosen with w ≥ 0 so equal rotations are written alike.
    """
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    quaternion = (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
    rounded = tuple(round(component, 12) + 0.0 for component in quaternion)
    if rounded[0] < 0 or (rounded[0] == 0 and next(c for c in rounded if c != 0) < 0):
        rounded = tuple(-component + 0.0 for component in rounded)
    w, x, y, z = rounded
    return w, x, y, z
