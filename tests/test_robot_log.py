"""The log format: reading, the checks that name file, column and line, and writing."""

from __future__ import annotations

import math

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.studies.robot_log import RobotLog, read_log

P = oa.RobotParameters.paper()
HEADER = "t,u1,u2,u3,phi1,phi2,phi3"


def _write(tmp_path, lines, name="log.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _rows(count=5, dt=0.01):
    return [f"{k * dt:.3f},1,2,3,{0.05 * k},{-0.05 * k},{0.01 * k}" for k in range(count)]


def test_a_log_with_comments_extra_columns_and_pose_reads_as_written(tmp_path):
    lines = ["# robot 7, 2026-12-21", "t,u1,u2,u3,phi1,phi2,phi3,x,y,theta,battery"]
    for k in range(4):
        th = math.pi - 0.1 + 0.1 * k  # wraps past pi: unwrapped on reading
        th = math.atan2(math.sin(th), math.cos(th))
        lines.append(f"{0.01 * k},1,-2,3,{0.1 * k},{0.2 * k},0.5,{k * 1e-3},0,{th},11.9")
    log = read_log(_write(tmp_path, lines), P)
    np.testing.assert_allclose(log.time, [0, 0.01, 0.02, 0.03])
    np.testing.assert_allclose(log.voltages[:, 2], [1, -2, 3])
    np.testing.assert_allclose(log.encoder_angles[1], [0, 0.2, 0.4, 0.6])
    np.testing.assert_allclose(np.diff(log.pose[2]), 0.1, atol=1e-12)  # unwrapped
    assert log.n_wheels == 3 and "log.csv" in log.source


def test_to_csv_round_trips_and_is_written_atomically(tmp_path):
    t = np.linspace(0, 1, 11)
    log = RobotLog.from_arrays(P, t, np.ones((3, 11)), np.outer([1, 2, 3], t), np.zeros((3, 11)))
    path = log.to_csv(tmp_path / "out.csv", comment="made by a test")
    assert path.read_text().startswith("# made by a test\nt,u1,u2,u3,phi1,phi2,phi3,x,y,theta\n")
    again = read_log(path, P)
    np.testing.assert_allclose(again.encoder_angles, log.encoder_angles, rtol=1e-9)
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


@pytest.mark.parametrize(
    ("lines", "match"),
    [
        (["t,u1,u2,u3,phi1,phi2", "0,1,2,3,0,0"], r"missing column\(s\) \['phi3'\]"),
        ([HEADER.replace(",u3", ""), "0,1,2,0,0,0"], r"missing column\(s\) \['u3'\]"),
        (
            [HEADER + ",u4,phi4", "0,1,2,3,0,0,0,4,0", "0.1,1,2,3,0,0,0,4,0"],
            r"\['u4', 'phi4'\] are for more wheels than the robot's 3",
        ),
        (
            [HEADER, "0,1,2,3,0,0,0", "0.01,1,2,x,0,0,0"],
            r"line 4, column 'u3': 'x' is not a number",
        ),
        ([HEADER, "0,1,2,3,0,0,0", "0.01,1,2,3,nan,0,0"], r"line 4, column 'phi1': nan"),
        ([HEADER, "0,1,2,3,0,0,0", "0,1,2,3,0,0,0"], r"line 4, column 't': time 0.0 s does not"),
        (
            [HEADER, "0,1,2,3,0,0,0", "0.01,1,2,3,0,45,0"],
            r"line 4, column 'phi2': the angle jumps by 45 rad .* \(degrees or counts\?\)",
        ),
        ([HEADER, "0,1,2,3,0,0,0", "0.01,1,2,3,0,0"], r"line 4: 6 fields; the header has 7"),
        (
            [HEADER + ",x,y", "0,1,2,3,0,0,0,0,0"],
            r"the pose needs x, y and theta; missing \['theta'\]",
        ),
        ([HEADER, "0,1,2,3,0,0,0"], r"1 data rows; at least 2"),
        (["# only a comment"], r"no header line"),
        ([HEADER + ",t", "0,1,2,3,0,0,0,0"], r"column\(s\) \['t'\] appear twice"),
    ],
)
def test_a_bad_log_is_refused_naming_file_column_and_line(tmp_path, lines, match):
    path = _write(tmp_path, ["# a comment line first", *lines])
    with pytest.raises(ValueError, match=match) as err:
        read_log(path, P)
    assert str(path) in str(err.value)


def test_a_log_too_large_is_refused_before_reading(tmp_path, monkeypatch):
    from omni_analysis.studies import robot_log

    path = _write(tmp_path, [HEADER, *_rows()])
    monkeypatch.setattr(robot_log, "MAX_LOG_BYTES", 10)
    with pytest.raises(ValueError, match="bytes is more than the 10 read"):
        read_log(path, P)


def test_a_parquet_log_reads_like_the_csv(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    csv = read_log(_write(tmp_path, [HEADER, *_rows()]), P)
    frame = pd.DataFrame({"t": csv.time, "u1": 1.0, "u2": 2.0, "u3": 3.0, "note": "x"})
    for i in range(3):
        frame[f"phi{i + 1}"] = csv.encoder_angles[i]
    frame.to_parquet(tmp_path / "log.parquet")
    log = read_log(tmp_path / "log.parquet", P)
    np.testing.assert_array_equal(log.encoder_angles, csv.encoder_angles)
    frame.loc[2, "t"] = 0.0
    frame.to_parquet(tmp_path / "bad.parquet")
    with pytest.raises(ValueError, match=r"bad.parquet', row 3, column 't'"):
        read_log(tmp_path / "bad.parquet", P)


def test_arrays_of_the_wrong_shape_are_refused():
    with pytest.raises(ValueError, match="pose must have 3 rows"):
        RobotLog.from_arrays(P, [0, 1], np.ones((3, 2)), np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="voltages must be a 2-D array"):
        RobotLog.from_arrays(P, [0, 1], np.ones(2), np.zeros((3, 2)))
