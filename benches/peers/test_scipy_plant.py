"""Checks of the SciPy peer on its own, against closed forms (not against the Rust plant).

    PEER_RUN_JSON=target/peers/dt1e-4/run.json python -m unittest test_scipy_plant

run.sh runs them before the comparison, on the parameters the Rust example wrote.
"""

import json
import math
import os
import unittest

import numpy as np
from scipy.integrate import solve_ivp

from scipy_plant import Plant

RUN_JSON = os.environ.get("PEER_RUN_JSON", "")


@unittest.skipUnless(os.path.exists(RUN_JSON), "set PEER_RUN_JSON to a run.json of peer_timeline")
class PeerAgainstClosedForms(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(RUN_JSON) as fh:
            cls.params = json.load(fh)["params"]
        cls.plant = Plant(cls.params)

    def test_orifice_is_the_root_law_above_the_transition_and_continuous_at_it(self):
        pl = self.plant
        area, dp = 1e-5, 4e5
        expected = pl.p["hydraulics.discharge_coefficient"] * area * math.sqrt(
            2.0 * dp / pl.p["hydraulics.oil_density_kg_per_m3"])
        self.assertAlmostEqual(pl.orifice(area, dp) / expected, 1.0, places=12)
        below, above = pl.orifice(area, pl.p_t * (1 - 1e-9)), pl.orifice(area, pl.p_t * (1 + 1e-9))
        self.assertLess(abs(below - above), 1e-8 * above)
        # Slope continuous too: the cubic's slope at the joint equals the root's, k*A/(2 sqrt(p_t)).
        h = 1e-5 * pl.p_t
        slope_in = (pl.orifice(area, pl.p_t - h) - pl.orifice(area, pl.p_t - 2 * h)) / h
        self.assertLess(abs(slope_in / (pl.k * area / (2 * math.sqrt(pl.p_t))) - 1.0), 2e-4)
        self.assertEqual(pl.orifice(area, -dp), -pl.orifice(area, dp))

    def test_standstill_kingpin_torque_is_paper_eq_1(self):
        # T_W = W*u*sqrt(B^2/8 + E^2); the paper prints 388.37 N*m for the MF135.
        self.assertLess(abs(self.plant.scrub_standstill / 388.37 - 1.0), 0.003)

    def test_held_valve_pump_line_settles_where_pump_leakage_and_relief_balance(self):
        # Valve centred, engine at 2000 rpm: Q - C_l*p = G*(p - p_crack), so
        # p = (Q + G*p_crack)/(C_l + G); the edges' clearance leakage into the chambers
        # shifts it by ~0.03 % (bound 0.1 %).
        pl = self.plant
        u = {"sa_current_a": 0.0, "sb_current_a": 0.0, "aux_left_current_a": 0.0,
             "aux_right_current_a": 0.0, "v1_current_a": 0.0, "v2_current_a": 0.0,
             "aux_motor_voltage_v": 0.0, "engine_speed_rpm": 2000.0, "vehicle_speed_m_per_s": 0.0}
        f = pl.rhs(u, (0.0, 0.0, 0.0, 0.0))
        sol = solve_ivp(f, (0.0, 0.5), pl.initial_state(), method="LSODA", rtol=1e-8,
                        atol=1e-8 * np.maximum(np.abs(pl.initial_state()), 1.0))
        q = pl.pump_q_per_rpm * 2000.0
        expected = (q + pl.relief_g * pl.relief_crack) / (pl.pump_leak + pl.relief_g)
        self.assertLess(abs(sol.y[0, -1] / expected - 1.0), 1e-3)
        # And the rod has not moved: the closed centre locks it.
        self.assertLess(abs(sol.y[4, -1]), 1e-9)


if __name__ == "__main__":
    unittest.main()
