"""Object YAML: both layouts, units, Euler conventions, pose overrides and every bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from eegrasp.errors import InputError
from eegrasp.objects import load_object, parse_pose
from tests.conftest import OBJECTS


def Rx(a: float) -> np.ndarray:
    """Rotation about x by a degrees, written out by hand."""
    c, s = np.cos(np.radians(a)), np.sin(np.radians(a))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a: float) -> np.ndarray:
    """Rotation about y by a degrees."""
    c, s = np.cos(np.radians(a)), np.sin(np.radians(a))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a: float) -> np.ndarray:
    """Rotation about z by a degrees."""
    c, s = np.cos(np.radians(a)), np.sin(np.radians(a))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def write(tmp_path: Path, text: str, name: str = "obj.yaml") -> Path:
    """Write a YAML object file."""
    p = tmp_path / name
    p.write_text(text)
    return p


BASE = """name: thing
superquadric: {size: [3, 2, 4], exponents: [1.0, 0.5], unit: cm}
pose:
  position: [0.0, 0.01, 0.22]
  unit: m
  rotation: {euler: [30, 40, 50], unit: deg, convention: zyz}
mass: 0.2
"""


def test_paper_objects_load_in_si_with_the_papers_values() -> None:
    """object01-03: sizes in cm → m, positions in m, ZYZ rotation matrices written out by hand."""
    o1 = load_object(OBJECTS / "object01.yaml")
    s = o1.superquadric
    np.testing.assert_allclose(s.a, [0.0325, 0.0375, 0.027])
    np.testing.assert_allclose(s.eps, [1.0, 0.2])
    np.testing.assert_allclose(s.position, [0.01, 0.0, 0.22])
    # ZYZ (90, -90, 0) = Rz(90) Ry(-90) Rz(0)
    np.testing.assert_allclose(s.rotation, Rz(90) @ Ry(-90), atol=1e-12)
    np.testing.assert_allclose(s.rotation, [[0, -1, 0], [0, 0, -1], [1, 0, 0]], atol=1e-12)
    assert o1.euler_deg == (90.0, -90.0, 0.0) and o1.euler_convention == "ZYZ"
    np.testing.assert_allclose(o1.external_wrench(), [0, 0, -0.1 * 9.80665, 0, 0, 0])
    o2 = load_object(OBJECTS / "object02.yaml").superquadric
    np.testing.assert_allclose(o2.a, [0.0289, 0.03, 0.04825])
    np.testing.assert_allclose(o2.rotation, Ry(-90), atol=1e-12)
    o3 = load_object(OBJECTS / "object03.yaml").superquadric
    np.testing.assert_allclose(o3.a, [0.0175, 0.0225, 0.03])
    np.testing.assert_allclose(o3.eps, [0.1, 0.1])
    np.testing.assert_allclose(o3.position, [0.0, 0.0, 0.22])
    np.testing.assert_allclose(o3.rotation, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("path", sorted(OBJECTS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_object_loads_above_the_palm(path: Path) -> None:
    """Every shipped object is valid, convex and clear of the palm plane."""
    o = load_object(path)
    assert o.warnings == ()
    assert o.superquadric.lowest_z() > 0.0
    assert np.all(o.superquadric.eps <= 2.0)


def test_rpy_is_urdf_roll_pitch_yaw_and_differs_from_zyz(tmp_path: Path) -> None:
    """rpy = Rz(yaw)·Ry(pitch)·Rx(roll) (extrinsic x-y-z); zyz = Rz·Ry·Rz; they differ in general."""
    rpy = load_object(write(tmp_path, BASE.replace("zyz", "rpy"))).superquadric.rotation
    zyz = load_object(write(tmp_path, BASE, "b.yaml")).superquadric.rotation
    np.testing.assert_allclose(rpy, Rz(50) @ Ry(40) @ Rx(30), atol=1e-12)
    np.testing.assert_allclose(zyz, Rz(30) @ Ry(40) @ Rz(50), atol=1e-12)
    assert not np.allclose(rpy, zyz)
    intrinsic = load_object(write(tmp_path, BASE.replace("zyz", "ZYX"), "c.yaml")).superquadric.rotation
    np.testing.assert_allclose(intrinsic, Rz(30) @ Ry(40) @ Rx(50), atol=1e-12)
    rad = BASE.replace(
        "[30, 40, 50], unit: deg",
        f"[{float(np.radians(30))!r}, {float(np.radians(40))!r}, {float(np.radians(50))!r}], unit: rad",
    )
    np.testing.assert_allclose(
        load_object(write(tmp_path, rad, "d.yaml")).superquadric.rotation, zyz, atol=1e-12
    )


def test_units_convert(tmp_path: Path) -> None:
    """The same object in m, cm and mm gives the same SI values."""
    vals = []
    for unit, k in (("m", 1.0), ("cm", 100.0), ("mm", 1000.0)):
        text = (
            f"superquadric: {{size: [{0.03 * k!r}, {0.02 * k!r}, {0.04 * k!r}], "
            f"exponents: [1, 1], unit: {unit}}}\n"
            f"pose: {{position: [0, 0, {0.22 * k!r}], unit: {unit}}}\n"
        )
        vals.append(load_object(write(tmp_path, text, f"{unit}.yaml")).superquadric)
    for v in vals[1:]:
        np.testing.assert_allclose(v.a, vals[0].a, rtol=1e-12)
        np.testing.assert_allclose(v.position, vals[0].position, rtol=1e-12)


def test_lambda_form_matches_structured_form(tmp_path: Path) -> None:
    """The paper's compact Λ with its units equals the structured file for object01."""
    text = (
        "name: object01\nlambda: [3.25, 3.75, 2.7, 1.0, 0.2, 0.01, 0.0, 0.22, 90.0, -90.0, 0.0]\n"
        "lambda_units: {size: cm, position: m, angles: deg}\n"
    )
    a = load_object(write(tmp_path, text)).superquadric
    b = load_object(OBJECTS / "object01.yaml").superquadric
    for f in ("a", "eps", "position", "rotation"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-12)
    mm = text.replace("size: cm", "size: mm").replace("3.25, 3.75, 2.7", "32.5, 37.5, 27.0")
    np.testing.assert_allclose(load_object(write(tmp_path, mm, "mm.yaml")).superquadric.a, b.a)


def test_matrix_and_quaternion_rotations(tmp_path: Path) -> None:
    """A rotation matrix or a unit quaternion (xyzw or wxyz) gives that rotation; Euler ZYZ is recorded."""
    R = Rz(90) @ Ry(-90)
    m = BASE.replace(
        "{euler: [30, 40, 50], unit: deg, convention: zyz}", f"{{matrix: {R.round(12).tolist()}}}"
    )
    o = load_object(write(tmp_path, m))
    np.testing.assert_allclose(o.superquadric.rotation, R, atol=1e-12)
    assert o.euler_convention == "ZYZ"  # recorded angles reproduce the matrix (angles are not unique)
    back = Rotation.from_euler("ZYZ", o.euler_deg, degrees=True).as_matrix()
    np.testing.assert_allclose(back, R, atol=1e-9)
    h = float(np.sqrt(0.5))
    q = BASE.replace(
        "{euler: [30, 40, 50], unit: deg, convention: zyz}", f"{{quaternion: [0, 0, {h!r}, {h!r}]}}"
    )
    np.testing.assert_allclose(
        load_object(write(tmp_path, q, "q.yaml")).superquadric.rotation, Rz(90), atol=1e-12
    )
    q2 = q.replace(f"[0, 0, {h!r}, {h!r}]", f"[{h!r}, 0, 0, {h!r}], order: wxyz")
    np.testing.assert_allclose(
        load_object(write(tmp_path, q2, "q2.yaml")).superquadric.rotation, Rz(90), atol=1e-12
    )


def test_gravity_and_wrench(tmp_path: Path) -> None:
    """mass → m·g (gravity vector settable); an explicit wrench is used as is; neither → zero."""
    o = load_object(write(tmp_path, BASE + "gravity: [0, -9.81, 0]\n"))
    np.testing.assert_allclose(o.external_wrench(), [0, -0.2 * 9.81, 0, 0, 0, 0])
    w = load_object(write(tmp_path, BASE + "wrench: [1, 2, 3, 0.1, 0.2, 0.3]\n", "w.yaml"))
    np.testing.assert_allclose(w.external_wrench(), [1, 2, 3, 0.1, 0.2, 0.3])
    n = load_object(write(tmp_path, BASE.replace("mass: 0.2\n", ""), "n.yaml"))
    np.testing.assert_allclose(n.external_wrench(), np.zeros(6))


def test_pose_override() -> None:
    """--pose replaces the file's pose (metres, degrees, zyz unless told) and is re-checked."""
    o = load_object(OBJECTS / "object03.yaml", pose_override="0.0,0.01,0.25,0,90,0")
    np.testing.assert_allclose(o.superquadric.position, [0.0, 0.01, 0.25])
    np.testing.assert_allclose(o.superquadric.rotation, Ry(90), atol=1e-12)
    assert o.euler_deg == (0.0, 90.0, 0.0)
    p = parse_pose("0, 0, 0.3, 10, 20, 30, rpy")
    np.testing.assert_allclose(p.rotation, Rz(30) @ Ry(20) @ Rx(10), atol=1e-12)
    assert p.convention == "xyz"
    with pytest.raises(InputError, match=r"--pose.*inside the palm"):
        load_object(OBJECTS / "object03.yaml", pose_override="0,0,0.01,0,0,0")


@pytest.mark.parametrize(
    "text", ["1,2,3", "0,0,0.2,0,0,x", "0,0,0.2,0,0,0,abc", "0,0,nan,0,0,0", "0,0,0.2,0,0,0,zyz,9"]
)
def test_parse_pose_errors(text: str) -> None:
    """Malformed --pose values name the option and show the expected form."""
    with pytest.raises(InputError) as exc:
        parse_pose(text)
    assert exc.value.message.startswith("--pose") and "\n" not in exc.value.message
    assert exc.value.exit_code == 2


BAD = [
    ("size: [3, 2, 4]", "size: [-3, 2, 4]", "superquadric.size[0]", "must be > 0"),
    ("size: [3, 2, 4]", "size: [3, 0, 4]", "superquadric.size[1]", "must be > 0"),
    ("exponents: [1.0, 0.5]", "exponents: [0.0, 0.5]", "superquadric.exponents[0]", "must be > 0"),
    ("exponents: [1.0, 0.5]", "exponents: [1.0, -1]", "superquadric.exponents[1]", "must be > 0"),
    ("size: [3, 2, 4]", "size: [3, .nan, 4]", "superquadric.size[1]", "not a finite number"),
    ("position: [0.0, 0.01, 0.22]", "position: [0.0, .inf, 0.22]", "pose.position[1]", "not a finite"),
    ("mass: 0.2", "mass: .nan", "mass", "not a finite"),
    ("unit: cm}", "unit: inch}", "superquadric.unit", "unknown unit"),
    ("unit: deg", "unit: degrees", "pose.rotation.unit", "unknown unit"),
    ("convention: zyz", "convention: zxy7", "pose.rotation.convention", "unknown rotation convention"),
    ("convention: zyz", "convention: zzy", "pose.rotation.convention", "unknown rotation convention"),
    (
        "{euler: [30, 40, 50], unit: deg, convention: zyz}",
        "{matrix: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}",
        "pose.rotation.matrix",
        "not a rotation",
    ),
    (
        "{euler: [30, 40, 50], unit: deg, convention: zyz}",
        "{matrix: [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]}",
        "pose.rotation.matrix",
        "not a rotation",
    ),
    (
        "{euler: [30, 40, 50], unit: deg, convention: zyz}",
        "{quaternion: [0, 0, 1, 1]}",
        "pose.rotation.quaternion",
        "not a unit quaternion",
    ),
    ("position: [0.0, 0.01, 0.22]", "position: [0.0, 0.01, 0.03]", "pose.position", "inside the palm"),
    ("mass: 0.2", "mas: 0.2", "mas", "did you mean 'mass'"),
    ("unit: m\n", "units: m\n", "pose.units", "did you mean 'unit'"),
    ("mass: 0.2", "mass: heavy", "mass", "expected a number"),
    ("mass: 0.2", "mass: -1", "mass", "must be > 0"),
    ("mass: 0.2", "mass: true", "mass", "expected a number"),
    (", unit: deg, convention: zyz}", "}", "pose.rotation.unit", "missing"),
    (", convention: zyz}", "}", "pose.rotation.convention", "missing"),
    ("  unit: m\n", "", "pose.unit", "missing"),
    ("mass: 0.2", "mass: 0.2\nmass: 0.3", "line", "duplicate key"),
    ("size: [3, 2, 4]", "size: [3, 2]", "superquadric.size", "list of 3"),
]


@pytest.mark.parametrize(("old", "new", "field", "problem"), BAD, ids=[b[3] + ":" + b[2] for b in BAD])
def test_bad_input_one_line_naming_file_field_and_fix(
    tmp_path: Path, old: str, new: str, field: str, problem: str
) -> None:
    """Each bad value: InputError (exit 2), one line with the file, the field, the problem and a fix."""
    assert old in BASE
    path = write(tmp_path, BASE.replace(old, new, 1))
    with pytest.raises(InputError) as exc:
        load_object(path)
    msg = exc.value.message
    assert exc.value.exit_code == 2
    assert "\n" not in msg and str(path) in msg and field in msg and problem in msg, msg
    assert "(fix:" in msg


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        (b"", "empty file"),
        (b"   \n# just a comment\n", "empty file"),
        (b"\x00\x01\x02binary", "binary file"),
        (b"\xff\xfe\xfa", "not UTF-8"),
        (b"name: [unclosed\n", "YAML syntax error"),
        (b"- a\n- list\n", "expected a mapping"),
        (b"name: x\n" + b"#" * 1_100_000, "too large"),
    ],
)
def test_bad_files(tmp_path: Path, content: bytes, problem: str) -> None:
    """Empty, binary, non-UTF-8, malformed, non-mapping and huge files: one clear line each."""
    p = tmp_path / "bad.yaml"
    p.write_bytes(content)
    with pytest.raises(InputError) as exc:
        load_object(p)
    assert problem in exc.value.message and str(p) in exc.value.message
    assert "\n" not in exc.value.message


def test_missing_file_and_directory(tmp_path: Path) -> None:
    """A missing path or a directory is an input error, not a traceback."""
    with pytest.raises(InputError, match=r"nope\.yaml: object file not found"):
        load_object(tmp_path / "nope.yaml")
    with pytest.raises(InputError, match="directory"):
        load_object(tmp_path)


def test_lambda_errors(tmp_path: Path) -> None:
    """The compact form must state its units, have 11 numbers and not mix with superquadric:."""
    lam = "lambda: [3, 2, 4, 1, 1, 0, 0, 0.22, 0, 0, 0]\n"
    with pytest.raises(InputError, match=r"lambda_units.*must state its units"):
        load_object(write(tmp_path, lam))
    with pytest.raises(InputError, match=r"lambda_units.angles.*missing"):
        load_object(write(tmp_path, lam + "lambda_units: {size: cm, position: m}\n", "b.yaml"))
    with pytest.raises(InputError, match="list of 11"):
        load_object(
            write(tmp_path, "lambda: [1, 2]\nlambda_units: {size: cm, position: m, angles: deg}\n", "c.yaml")
        )
    with pytest.raises(InputError, match="not both"):
        load_object(write(tmp_path, BASE + lam, "d.yaml"))
    with pytest.raises(InputError, match=r"lambda\[4\].*must be > 0"):
        load_object(
            write(
                tmp_path,
                lam.replace("1, 1, 0, 0", "1, 0, 0, 0")
                + "lambda_units: {size: cm, position: m, angles: deg}\n",
                "e.yaml",
            )
        )


def test_nonconvex_exponent_warns(tmp_path: Path) -> None:
    """Exponents above 2 load with a warning that the shape is not convex."""
    o = load_object(write(tmp_path, BASE.replace("exponents: [1.0, 0.5]", "exponents: [2.5, 0.5]")))
    assert len(o.warnings) == 1 and "not convex" in o.warnings[0]


def test_pose_can_come_from_the_command_line_only(tmp_path: Path) -> None:
    """A file without a pose needs --pose; with it, the object is placed there."""
    path = write(tmp_path, "superquadric: {size: [3, 3, 3], exponents: [1, 1], unit: cm}\n")
    with pytest.raises(InputError, match=r"pose: missing.*--pose"):
        load_object(path)
    o = load_object(path, pose_override="0,0,0.22,0,0,0")
    np.testing.assert_allclose(o.superquadric.position, [0, 0, 0.22])
    assert o.name == "obj"  # the file name when no name is given
