"""Reading and validating identification logs (pendolo.identify.logs)."""

import numpy as np
import pytest

from pendolo.errors import InputError
from pendolo.identify.logs import (
    format_csv,
    parse_table,
    read_coast_log,
    read_rig_log,
    read_speed_log,
    read_table,
)
from pendolo.params import SensorParams

SENSORS = SensorParams()


def table(text):
    return parse_table(text, "log.csv")


def test_comments_blank_lines_and_line_numbers():
    tab = table("# header comment\n\nt, omega ,V_a\n1,259.2,23.7\n# mid\n2,259.3,23.7\n")
    assert tab.names == ("t", "omega", "V_a")
    assert tab.rows == (("1", "259.2", "23.7"), ("2", "259.3", "23.7"))
    assert tab.lines == (4, 6)


def test_a_utf8_bom_is_accepted(tmp_path):
    f = tmp_path / "bom.csv"
    f.write_bytes("\ufefft,omega\n1,2\n".encode())
    assert read_table(f).names == ("t", "omega")


@pytest.mark.parametrize(("text", "message"), [
    ("", "log.csv: no header row"),
    ("# only a comment\n", "log.csv: no header row"),
    ("t,,omega\n1,2,3\n", "log.csv: line 1: empty column name"),
    ("t,t\n1,2\n", "log.csv: line 1: column 't' appears more than once"),
    ("t,omega\n1,2\n3\n", "log.csv: line 3: expected 2 fields (t, omega), got 1"),
    ('t,omega\n1,"2\n3"\n', "log.csv: fields must not span lines"),
])
def test_malformed_files(text, message):
    with pytest.raises(InputError) as info:
        table(text)
    assert str(info.value).startswith(message)


def test_unreadable_file(tmp_path):
    with pytest.raises(InputError, match=r"missing\.csv: cannot read CSV file"):
        read_table(tmp_path / "missing.csv")
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_table(tmp_path / "bin.csv")


MOTOR = "t,rev_per_s,V_a\n1,41.25,23.7\n2,41.26,23.7\n3,41.24,23.7\n"


def test_speed_log_units():
    log = read_speed_log(table(MOTOR))
    assert log.omega == pytest.approx(2 * np.pi * np.array([41.25, 41.26, 41.24]))
    assert log.V_a.tolist() == [23.7] * 3 and log.voltage_column


@pytest.mark.parametrize(("text", "kwargs", "message"), [
    ("t,V_a\n1,2\n2,2\n3,2\n", {},
     "log.csv: missing column 'omega' or 'rev_per_s' (columns found: t, V_a)"),
    ("t,omega,rev_per_s,V_a\n1,2,3,4\n2,2,3,4\n3,2,3,4\n", {},
     "log.csv: give one of the columns 'omega' or 'rev_per_s', not both"),
    ("t,omega\n1,2\n2,2\n3,2\n", {}, "log.csv: missing the armature voltage"),
    (MOTOR, {"voltage": 24.0}, "log.csv: give the armature voltage either as the column"),
    ("t,omega,V_a\n1,260,23.7\n2,abc,23.7\n3,260,23.7\n", {},
     "log.csv: line 3, column 'omega': must be a number, got 'abc'"),
    ("t,omega,V_a\n1,260,23.7\n2,inf,23.7\n3,260,23.7\n", {},
     "log.csv: line 3, column 'omega': must be a finite number, got 'inf'"),
    ("t,omega,V_a\n1,260,23.7\n2,0,23.7\n3,260,23.7\n", {},
     "log.csv: line 3, column 'omega': must not be 0, got '0'"),
    ("t,omega,V_a\n1,260,23.7\n2,-260,23.7\n3,260,23.7\n", {},
     "log.csv: line 3, column 'omega': the speed must have the sign of V_a = 23.7 V, "
     "got '-260'"),
    ("t,omega,V_a\n1,260,23.7\n", {}, "log.csv: too few data rows: need >= 3, got 1"),
    ("t,omega,V_a\n1,260,23.7\n2,260,23.7\n2,260,23.7\n", {},
     "log.csv: line 4, column 't': time must increase strictly, got 2 s after 2 s"),
    ("t,omega,V_a\n1,260,23.7\n3,260,23.7\n2,260,23.7\n", {},
     "log.csv: line 4, column 't': time must increase strictly, got 2 s after 3 s"),
    (MOTOR, {"start": 2.5}, "log.csv: too few data rows: need >= 3, got 1"),
])
def test_speed_log_errors_name_line_column_rule_value(text, kwargs, message):
    with pytest.raises(InputError) as info:
        read_speed_log(table(text), **kwargs)
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_window_keeps_the_rows_between_start_and_stop():
    text = "t,omega\n" + "".join(f"{k},{260 + k}\n" for k in range(10))
    log = read_speed_log(table(text), voltage=24.0, start=2.0, stop=6.0)
    assert log.t.tolist() == [2.0, 3.0, 4.0, 5.0, 6.0]


def test_coast_log_from_ticks_and_from_metres():
    rows = "".join(f"{0.01 * k},{1000 * k},{-1000 + k}\n" for k in range(12))
    log = read_coast_log(table("t,x_ticks,phi_ticks\n" + rows), SENSORS)
    assert log.x[1] == pytest.approx(1000 * 0.39 / 39540)
    assert log.theta is not None and log.theta[1] - log.theta[0] == pytest.approx(np.pi / 1000)
    log_m = read_coast_log(table("t,x\n" + "".join(f"{k},{0.1 * k}\n" for k in range(12))),
                           SENSORS)
    assert log_m.theta is None and log_m.x[3] == pytest.approx(0.3)
    with pytest.raises(InputError, match="give one of the columns 'x' or 'x_ticks'"):
        read_coast_log(table("t,x,x_ticks\n" + "".join(f"{k},2,3\n" for k in range(12))),
                       SENSORS)
    with pytest.raises(InputError, match="too few data rows: need >= 10, got 2"):
        read_coast_log(table("t,x\n1,0\n2,0\n"), SENSORS)


def rig_text(n=25, bridge=True, duty="0.1"):
    head = "t,duty,x_ticks,phi_ticks" + (",bridge" if bridge else "")
    rows = [f"{0.01 * k},{duty},{k},{-1000}" + (",coast" if bridge and k > 10 else
                                                ",brake" if bridge else "")
            for k in range(n)]
    return "\n".join([head, *rows]) + "\n"


def test_rig_log():
    log = read_rig_log(table(rig_text()))
    assert len(log) == 25 and log.coast.sum() == 14 and log.duty[0] == 0.1
    assert not read_rig_log(table(rig_text(bridge=False))).coast.any()   # default brake


@pytest.mark.parametrize(("text", "message"), [
    (rig_text(duty="1.5"), "log.csv: line 2, column 'duty': must be >= -1 and <= 1, got '1.5'"),
    (rig_text().replace("coast", "off", 1),
     "log.csv: line 13, column 'bridge': must be one of brake, coast, got 'off'"),
    (rig_text(n=5), "log.csv: too few data rows: need >= 20, got 5"),
    (rig_text().replace(",-1000", "", 1), "log.csv: line 2: expected 5 fields"),
    ("t,duty,x_ticks\n" + "1,0,0\n" * 25, "log.csv: line 3, column 't': time must increase"),
])
def test_rig_log_errors(text, message):
    with pytest.raises(InputError) as info:
        read_rig_log(table(text))
    assert str(info.value).startswith(message)


def test_rig_log_missing_column():
    text = "t,duty,x_ticks\n" + "".join(f"{0.01 * k},0,0\n" for k in range(25))
    with pytest.raises(InputError, match=r"missing column 'phi_ticks' \(columns found: t, "):
        read_rig_log(table(text))


def test_format_csv_round_trip():
    text = format_csv({"t": [0.0, 0.1], "x_ticks": [np.int64(3), -4], "bridge": ["brake",
                                                                                "coast"]},
                      comments=["made by a test"])
    assert text.splitlines()[0] == "# made by a test"
    tab = table(text)
    assert tab.rows == (("0", "3", "brake"), ("0.1", "-4", "coast"))
    with pytest.raises(ValueError, match="equal lengths"):
        format_csv({"a": [1], "b": [1, 2]})
