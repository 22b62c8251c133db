"""The rig's two layouts: the state vector and the packed constants, described once."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pendolo.params import preset
from pendolo.physics.layout import (
    N_CONSTANTS,
    RC,
    RIG_CONSTANTS,
    RIG_STATE,
    RS,
    STATE_SIZE,
    layout_table,
    pack,
    pack_many,
    unpack,
)
from pendolo.physics.rig import rest_state, rig_derivative_of, rig_dynamics

DOCS = Path(__file__).resolve().parents[2] / "docs" / "model.md"

THESIS = preset()
ROTOR = replace(THESIS, motor=replace(THESIS.motor, J_m=1e-5, beta=2e-5, L_a=2e-3,
                                      dead_band=0.05),
                cartpole=replace(THESIS.cartpole, F_c=0.1, v_c=0.02, eta=1e-3))


def test_indices_follow_the_descriptions():
    assert [(m.name, int(m)) for m in RS] == [(e.name, i) for i, e in enumerate(RIG_STATE)]
    assert [(m.name, int(m)) for m in RC] == [(k.name, i) for i, k in enumerate(RIG_CONSTANTS)]
    assert STATE_SIZE == 5 and [m.name for m in RS] == ["x", "x_dot", "theta", "theta_dot",
                                                         "i_a"]
    assert N_CONSTANTS == len(RC) == len({k.name for k in RIG_CONSTANTS})
    assert all(k.unit and k.meaning for k in RIG_CONSTANTS)


def test_pack_by_name():
    # each constant by hand from the parameters; the rotor reflected onto the cart with
    # G = tau_m / r (thesis ch. 9): M + J_m G^2, b + beta G^2
    cp, mo = ROTOR.cartpole, ROTOR.motor
    G2 = (mo.tau_m / mo.r) ** 2
    expected = {"M": cp.M + mo.J_m * G2, "m": cp.m, "L": cp.L, "J": cp.I + cp.m * cp.L**2,
                "g": cp.g, "b": cp.b + mo.beta * G2, "eta": cp.eta, "F_c": cp.F_c,
                "v_c": cp.v_c, "K": mo.K, "R_a": mo.R_a, "L_a": mo.L_a, "tau_m": mo.tau_m,
                "r": mo.r, "V_max": mo.V_max, "dead_band": mo.dead_band, "coast": 0.0}
    assert set(expected) == {k.name for k in RIG_CONSTANTS}
    c = pack(ROTOR)
    assert c.shape == (N_CONSTANTS,) and c.dtype == np.float64
    for name, value in expected.items():
        assert c[RC[name]] == pytest.approx(value, rel=1e-14), name
    assert unpack(c) == pytest.approx(expected, rel=1e-14)
    assert pack(ROTOR, bridge="coast")[RC.coast] == 1.0


def test_pack_rejects_what_is_not_a_rig():
    with pytest.raises(TypeError, match="RigParams"):
        pack(THESIS.cartpole)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown bridge 'open'"):
        pack(THESIS, bridge="open")
    with pytest.raises(ValueError, match=rf"shape \({N_CONSTANTS},\), got \(3,\)"):
        unpack([1.0, 2.0, 3.0])


def test_pack_many_is_one_row_per_rig():
    C = pack_many([THESIS, ROTOR, THESIS], bridge=["brake", "brake", "coast"])
    assert C.shape == (3, N_CONSTANTS)
    assert np.array_equal(C[1], pack(ROTOR))
    assert np.array_equal(C[2], pack(THESIS, bridge="coast"))
    assert np.array_equal(pack_many([THESIS, ROTOR]), np.stack([pack(THESIS), pack(ROTOR)]))
    assert pack_many([]).shape == (0, N_CONSTANTS)
    with pytest.raises(ValueError, match=r"one per rig \(2\), got 1"):
        pack_many([THESIS, ROTOR], bridge=["brake"])


def test_the_equations_read_the_row_by_name():
    # rig_derivative_of on a packed row is rig_dynamics, and a row of another rig changes
    # only what that rig changes: the row is read by name, not by a positional list
    s = rig_dynamics([0.05, 0.3, 3.0, -0.5, 0.2], 0.4, ROTOR)
    x_dd, th_dd, di_a = rig_derivative_of(0.3, 3.0, -0.5, 0.2, 0.4, 0.0, pack(ROTOR))
    assert (x_dd, th_dd, di_a) == (s[1], s[3], s[4])
    heavier = pack(ROTOR)
    heavier[RC.g] *= 2.0
    x_dd_g, th_dd_g, di_a_g = rig_derivative_of(0.3, 3.0, -0.5, 0.2, 0.4, 0.0, heavier)
    assert di_a_g == di_a and x_dd_g != x_dd and th_dd_g != th_dd


def test_states_of_many_rigs_stack():
    Y = np.stack([rest_state(THESIS), rest_state(ROTOR)])
    assert Y.shape == (2, STATE_SIZE)
    assert Y[:, RS.theta].tolist() == [np.pi, np.pi]


def test_numba_compiles_the_indices_as_constants():
    numba = pytest.importorskip("numba")

    @numba.njit
    def mass_and_coast(c):
        return c[RC.M] + c[RC.m], c[RC.coast] != 0.0

    c = pack(ROTOR, bridge="coast")
    assert mass_and_coast(c) == (c[RC.M] + c[RC.m], True)


def test_docs_list_the_layouts():
    assert layout_table() in DOCS.read_text(encoding="utf-8")
