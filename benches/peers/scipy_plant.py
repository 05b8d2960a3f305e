"""The steer-by-switch plant written again, as an engineer would with SciPy.

An independent implementation of the plant equations of docs/plant.md (crate
`sbs-hydraulics`): the same circuit (paper Fig 9 as the project reads it), the same
component laws, written from the document and the component source as plain
right-hand sides for `scipy.integrate.solve_ivp`. It shares no code with the Rust
plant; it shares the numbers: every parameter is read from the `run.json` the Rust
example `peer_timeline` writes (`crates/sbs-sim/examples/peer_timeline.rs`), which
holds the `PlantParams` of the vehicle file (default `vehicles/mf135.toml`) in SI
units, and the valve-command timeline.

State vector y (SI units, gauge pressures, tank at 0):

    0 p_P    main pump line pressure, Pa
    1 p_X    auxiliary pump line pressure, Pa
    2 p_A    chamber A pressure, Pa (pushes the rod to +s, steers left)
    3 p_B    chamber B pressure, Pa
    4 s      rod position from centre, m (+ = left)
    5 v      rod velocity, m/s
    6 x_m    main spool position, -1..1 (+ = SA side: P->A, B->T)
    7 xd_m   main spool velocity, 1/s
    8 x_x    auxiliary spool position, -1..1
    9 xd_x   auxiliary spool velocity, 1/s
   10 c_1    shut-off valve V1 (A line) closure, 0 open .. 1 closed
   11 c_2    shut-off valve V2 (B line) closure
   12 w_M    auxiliary motor speed, rad/s
   13 V_R    oil in the secondary reservoir, m^3
   14 X, 15 Y  vehicle rear-axle position, m;  16 psi  heading, rad

What is in, what is left out (inactive in the compared run, the plant benchmark's
10 s turn: SA/SB only, engine at 2000 rpm, 1.5 m/s, no fault):
- in: main pump with leakage, relief valve, pressure-compensated flow control valve,
  closed-centre 4/3 main valve (spool lag, overlap, linear edges, laminar clearance
  leakage), shut-off valves V1/V2 (their lag; open in this run, but their open
  area is in series with every main edge and scales the edge leakage), auxiliary
  line (its valve's clearance leakage connects it to the chambers, so p_X moves
  even with the aux circuit idle), auxiliary motor-pump with its inlet check valve
  and relief, secondary reservoir, cylinder with chamber volumes, cross-piston
  leakage, cavitation law of the bulk modulus, seal friction, end stops, road load
  (Eq 1 scrub torque with its speed decay, self-aligning torque), the parallel
  linkage, the kinematic single-track vehicle.
- out: faults (`PlantFault`: none set); open and tandem valve centres (the vehicle
  has `valve_centre = "closed"`; refused otherwise); the trapezoid linkage (the
  vehicle has `linkage.type = "parallel"`; refused otherwise); the coil windings'
  R/L lag (the timeline gives coil currents, as the plant benchmark does; the plant
  takes currents, so there is nothing to model between); the photo sensors and
  the ring (outputs only, they do not feed back on the plant).

The armatures are discrete state: each coil's armature pulls in at
|i| >= pick-up and drops out at |i| <= release (hysteresis, docs/plant.md
"Solenoids"); the currents are constant over a timeline segment, so the armatures
and the spool commands are constants of each segment, and each segment is one
`solve_ivp` call, restarted from the state the previous one ended in.
"""

import math

import numpy as np

P_ATM = 1.0e5  # Pa: gauge -1 bar is absolute vacuum (cavitation law)
BETA_FLOOR = 1.0e-4  # bulk modulus floor as a fraction of beta_0 (vapour cavity)
G_STANDARD = 9.80665  # m/s^2, turns the axle load W into a mass

N_STATES = 17  # the state vector of the header


class Plant:
    """The plant's parameters (from run.json) and its right-hand side."""

    def __init__(self, params):
        p = params
        self.p = p
        if p["hydraulics.valve_centre"] != "closed":
            raise ValueError("the peer models the closed-centre main valve only")
        if p["linkage.kind"] != "parallel":
            raise ValueError("the peer models the parallel linkage only")
        rho = p["hydraulics.oil_density_kg_per_m3"]
        self.beta0 = p["hydraulics.bulk_modulus_pa"]
        # Orifice law q = Cq*A*sqrt(2*dp/rho) = k*A*sqrt(dp).
        self.k = p["hydraulics.discharge_coefficient"] * math.sqrt(2.0 / rho)
        self.p_t = p["hydraulics.orifice_transition_pressure_pa"]
        # Main pump, relief.
        self.pump_q_per_rpm = p["hydraulics.pump_flow_m3_per_s"] / p["hydraulics.pump_rated_speed_rpm"]
        self.pump_leak = p["hydraulics.pump_leakage_m3_per_s_per_pa"]
        self.vol_p = p["hydraulics.pump_line_volume_m3"]
        self.relief_crack = p["hydraulics.relief_pressure_pa"]
        self.relief_g = p["hydraulics.relief_rated_flow_m3_per_s"] / p["hydraulics.relief_override_pa"]
        # Flow control valve: setting, and its metering orifice sized to pass the
        # setting at the minimum drop the compensator needs.
        q_set = p["hydraulics.flow_control_m3_per_s"]
        self.q_set = q_set if q_set > 0.0 else None
        self.fcv_area = (q_set / (self.k * math.sqrt(p["hydraulics.flow_control_min_drop_pa"]))
                         if self.q_set else None)
        # Valves.
        mv, xv = "hydraulics.main_valve.", "hydraulics.aux_valve."
        self.main = {n: p[mv + n] for n in ("spool_natural_frequency_rad_per_s", "spool_damping_ratio",
                                            "max_area_m2", "overlap_fraction", "leakage_m3_per_s_per_pa")}
        self.aux = {n: p[xv + n] for n in ("spool_natural_frequency_rad_per_s", "spool_damping_ratio",
                                           "max_area_m2", "overlap_fraction", "leakage_m3_per_s_per_pa")}
        self.solenoids = {
            "main": (p[mv + "solenoid.pickup_current_a"], p[mv + "solenoid.release_current_a"]),
            "aux": (p[xv + "solenoid.pickup_current_a"], p[xv + "solenoid.release_current_a"]),
            "shutoff": (p["hydraulics.shutoff_solenoid.pickup_current_a"],
                        p["hydraulics.shutoff_solenoid.release_current_a"]),
        }
        self.shutoff_open = p["hydraulics.shutoff_open_area_m2"]
        self.shutoff_leak_area = p["hydraulics.shutoff_leakage_area_m2"]
        self.shutoff_tau = p["hydraulics.shutoff_time_constant_s"]
        # Cylinder.
        bore, rod = p["hydraulics.cylinder_bore_m"], p["hydraulics.cylinder_rod_m"]
        annulus = math.pi / 4.0 * (bore ** 2 - rod ** 2)
        self.area_a = annulus if p["hydraulics.cylinder_kind"] == "doublerod" else math.pi / 4.0 * bore ** 2
        self.area_b = annulus
        self.half_stroke = p["hydraulics.cylinder_half_stroke_m"]
        self.vol_dead = p["hydraulics.cylinder_dead_volume_m3"]
        self.c_ab = p["hydraulics.cylinder_leakage_m3_per_s_per_pa"]
        self.f_coulomb = p["hydraulics.seal_coulomb_friction_n"]
        self.c_viscous = p["hydraulics.seal_viscous_friction_n_s_per_m"]
        self.v_eps = p["hydraulics.friction_velocity_scale_m_per_s"]
        self.mass = p["hydraulics.piston_mass_kg"] + p["linkage.steered_mass_kg"]
        self.k_stop = p["hydraulics.end_stop_stiffness_n_per_m"]
        self.d_stop = p["hydraulics.end_stop_damping_n_s_per_m"]
        # Auxiliary circuit.
        self.aux_q_per_rad = p["hydraulics.aux_pump_displacement_m3_per_rev"] / (2.0 * math.pi)
        self.aux_pump_leak = p["hydraulics.aux_pump_leakage_m3_per_s_per_pa"]
        self.vol_x = p["hydraulics.aux_line_volume_m3"]
        self.aux_crack = p["hydraulics.aux_relief_pressure_pa"]
        self.aux_relief_g = p["hydraulics.aux_relief_rated_flow_m3_per_s"] / p["hydraulics.aux_relief_override_pa"]
        # Permanent-magnet DC motor: k = rated voltage / no-load speed.
        self.motor_k = p["hydraulics.aux_motor_rated_voltage_v"] / p["hydraulics.aux_motor_no_load_speed_rad_per_s"]
        self.motor_r = p["hydraulics.aux_motor_resistance_ohm"]
        self.motor_j = p["hydraulics.aux_motor_inertia_kg_m2"]
        # Linkage and road (paper Eq 1: T_W = W*u*sqrt(B^2/8 + E^2), whole axle).
        self.r_k = p["linkage.kingpin_arm_m"]
        w = p["linkage.axle_load_n"]
        self.scrub_standstill = w * p["linkage.tyre_road_friction"] * math.sqrt(
            p["linkage.tyre_width_m"] ** 2 / 8.0 + p["linkage.kingpin_offset_m"] ** 2)
        self.scrub_residual = p["linkage.scrub_residual_fraction"]
        self.scrub_decay_speed = p["linkage.scrub_decay_speed_m_per_s"]
        self.trail = p["linkage.pneumatic_trail_m"] + p["linkage.caster_trail_m"]
        self.axle_mass = w / G_STANDARD
        self.wheelbase = p["vehicle.wheelbase_m"]
        self.reservoir0 = p["hydraulics.secondary_reservoir_volume_m3"]

    # --- component laws -------------------------------------------------------------

    def orifice(self, area, dp):
        """Turbulent orifice k*A*sqrt|dp|*sign(dp); below the transition pressure p_t
        the root is the odd cubic sqrt(p_t)*(1.25 r - 0.25 r^3), r = dp/p_t (same value
        and slope at |dp| = p_t, finite slope at 0)."""
        if area == 0.0:
            return 0.0
        if abs(dp) >= self.p_t:
            return math.copysign(self.k * area * math.sqrt(abs(dp)), dp)
        r = dp / self.p_t
        return self.k * area * math.sqrt(self.p_t) * (1.25 * r - 0.25 * r ** 3)

    @staticmethod
    def series(a1, a2):
        """Two turbulent orifices in series: 1/A^2 = 1/A1^2 + 1/A2^2."""
        if a1 <= 0.0 or a2 <= 0.0:
            return 0.0
        return a1 * a2 / math.sqrt(a1 * a1 + a2 * a2)

    @staticmethod
    def edge_area(x, valve):
        """A metering edge opens linearly from the overlap to full travel."""
        ov = valve["overlap_fraction"]
        return min(max((x - ov) / (1.0 - ov), 0.0), 1.0) * valve["max_area_m2"]

    def beta(self, p):
        """Effective bulk modulus: beta_0 at and above 0 bar gauge, falling linearly to
        1e-4*beta_0 at -1 bar gauge (vacuum), constant below."""
        if p >= 0.0:
            return self.beta0
        return self.beta0 * max((p + P_ATM) / P_ATM, BETA_FLOOR)

    @staticmethod
    def latch(pulled_in, current_a, solenoid):
        pickup, release = solenoid
        i = abs(current_a)
        if i >= pickup:
            return True
        if i <= release:
            return False
        return pulled_in

    def segment_commands(self, held, u):
        """Armatures after the coils carry the currents u (held = before), and the
        targets they give: main spool, aux spool, V1 and V2 closure."""
        a = {
            "sa": self.latch(held["sa"], u["sa_current_a"], self.solenoids["main"]),
            "sb": self.latch(held["sb"], u["sb_current_a"], self.solenoids["main"]),
            "aux_left": self.latch(held["aux_left"], u["aux_left_current_a"], self.solenoids["aux"]),
            "aux_right": self.latch(held["aux_right"], u["aux_right_current_a"], self.solenoids["aux"]),
            "v1": self.latch(held["v1"], u["v1_current_a"], self.solenoids["shutoff"]),
            "v2": self.latch(held["v2"], u["v2_current_a"], self.solenoids["shutoff"]),
        }
        # Both coils of one valve pulled in cancel: the spool stays centred.
        cmd = (float(a["sa"]) - float(a["sb"]), float(a["aux_left"]) - float(a["aux_right"]),
               float(a["v1"]), float(a["v2"]))
        return a, cmd

    def initial_state(self):
        y = np.zeros(N_STATES)
        y[13] = self.reservoir0
        return y

    # --- right-hand side ------------------------------------------------------------

    def rhs(self, u, cmd):
        """dy/dt for constant inputs u and spool/closure targets cmd."""
        k_mot, r_mot = self.motor_k, self.motor_r
        engine_rpm = u["engine_speed_rpm"]
        speed = u["vehicle_speed_m_per_s"]
        motor_v = u["aux_motor_voltage_v"]
        um, ux, u1, u2 = cmd
        wm = self.main["spool_natural_frequency_rad_per_s"]
        zm = self.main["spool_damping_ratio"]
        wx = self.aux["spool_natural_frequency_rad_per_s"]
        zx = self.aux["spool_damping_ratio"]
        lx = self.aux["leakage_m3_per_s_per_pa"]
        # Road load terms of this speed: each wheel carries half the axle's scrub
        # torque (decaying with rolling speed) and half the aligning torque
        # trail * lateral force, F_y = m_axle * V^2 * tan(delta) / L.
        scrub_each = 0.5 * self.scrub_standstill * (
            self.scrub_residual + (1.0 - self.scrub_residual) * math.exp(-abs(speed) / self.scrub_decay_speed))
        align_each_per_tan = self.trail * 0.5 * self.axle_mass * speed * speed / self.wheelbase
        orifice, series, edge_area = self.orifice, self.series, self.edge_area
        q_set, fcv_area = self.q_set, self.fcv_area
        open_full = self.shutoff_leak_area + self.shutoff_open

        def f(t, y):
            p_p, p_x, p_a, p_b, s, v, x_m, xd_m, x_x, xd_x, c_1, c_2, w_m, v_r = y[:14].tolist()
            psi = float(y[16])

            # Shut-off valves: open area (plus a leakage area when closed) in series
            # with the main valve's edges on their side; the edges' clearance leakage
            # flows through them too, so it scales with the opening.
            open_a = self.shutoff_leak_area + (1.0 - min(max(c_1, 0.0), 1.0)) * self.shutoff_open
            open_b = self.shutoff_leak_area + (1.0 - min(max(c_2, 0.0), 1.0)) * self.shutoff_open
            leak_a = self.main["leakage_m3_per_s_per_pa"] * open_a / open_full
            leak_b = self.main["leakage_m3_per_s_per_pa"] * open_b / open_full

            # Main valve (closed centre): x_m > 0 opens P->A and B->T, x_m < 0 P->B, A->T.
            e_left = edge_area(x_m, self.main)
            e_right = edge_area(-x_m, self.main)
            a_pa = series(e_left, open_a)
            a_pb = series(e_right, open_b)
            a_at = series(e_right, open_a)
            a_bt = series(e_left, open_b)
            if fcv_area is not None:
                # The flow control valve's metering orifice is in series on the P side.
                a_pa = series(a_pa, fcv_area)
                a_pb = series(a_pb, fcv_area)

            def supply(area, dp):
                q = orifice(area, dp)
                # Pressure compensation: the path never passes more than the setting.
                if q_set is not None and abs(q) > q_set:
                    q = math.copysign(q_set, q)
                return q

            q_pa = supply(a_pa, p_p - p_a) + leak_a * (p_p - p_a)
            q_pb = supply(a_pb, p_p - p_b) + leak_b * (p_p - p_b)
            q_at = orifice(a_at, p_a) + leak_a * p_a
            q_bt = orifice(a_bt, p_b) + leak_b * p_b

            # Main pump (engine driven, laminar leakage) and relief valve.
            q_pump = self.pump_q_per_rpm * engine_rpm - self.pump_leak * p_p
            q_relief = self.relief_g * (p_p - self.relief_crack) if p_p > self.relief_crack else 0.0

            # Auxiliary valve: ports straight to the chambers, returns to the
            # secondary reservoir; clearance leakage across every edge.
            e_xl = edge_area(x_x, self.aux)
            e_xr = edge_area(-x_x, self.aux)
            q_xa = orifice(e_xl, p_x - p_a) + lx * (p_x - p_a)
            q_xb = orifice(e_xr, p_x - p_b) + lx * (p_x - p_b)
            q_axt = orifice(e_xr, p_a) + lx * p_a
            q_bxt = orifice(e_xl, p_b) + lx * p_b

            # Auxiliary motor-pump; the inlet check valve stops any reverse flow, and
            # nothing is delivered once the secondary reservoir is empty.
            q_aux_raw = self.aux_q_per_rad * w_m - self.aux_pump_leak * p_x
            flowing = q_aux_raw > 0.0 and v_r > 0.0
            q_aux = q_aux_raw if flowing else 0.0
            q_aux_relief = self.aux_relief_g * (p_x - self.aux_crack) if p_x > self.aux_crack else 0.0
            pump_torque = self.aux_q_per_rad * p_x if flowing else 0.0
            motor_current = (motor_v - k_mot * w_m) / r_mot

            # Chamber volumes (never below a tenth of the dead volume).
            vol_a = max(self.vol_dead + self.area_a * (self.half_stroke + s), 0.1 * self.vol_dead)
            vol_b = max(self.vol_dead + self.area_b * (self.half_stroke - s), 0.1 * self.vol_dead)
            q_ab = self.c_ab * (p_a - p_b)  # cross-piston leakage

            # Node equations (V/beta(p)) dp/dt = sum of flows in.
            dp_p = (q_pump - q_relief - q_pa - q_pb) * self.beta(p_p) / self.vol_p
            dp_x = (q_aux - q_aux_relief - q_xa - q_xb) * self.beta(p_x) / self.vol_x
            dp_a = (q_pa + q_xa - q_at - q_axt - q_ab - self.area_a * v) * self.beta(p_a) / vol_a
            dp_b = (q_pb + q_xb - q_bt - q_bxt + q_ab + self.area_b * v) * self.beta(p_b) / vol_b

            # Rod: m dv/dt = A_A p_A - A_B p_B - F_seal - F_road - F_stop.
            sg = v / math.sqrt(v * v + self.v_eps * self.v_eps)  # smooth sign
            sin_d = min(max(s / self.r_k, -1.0), 1.0)  # parallel linkage s = r_K sin(delta)
            cos_d = math.sqrt(1.0 - sin_d * sin_d)
            tan_d = sin_d / cos_d
            ddelta_ds = 1.0 / (self.r_k * cos_d)  # each wheel's transmission, rad/m
            # Each wheel's kingpin torque (scrub opposing the turn, aligning torque
            # pushing towards centre) on the rod through its transmission.
            f_road = 2.0 * (scrub_each * sg + align_each_per_tan * tan_d) * ddelta_ds
            f_seal = self.f_coulomb * sg + self.c_viscous * v
            force = self.area_a * p_a - self.area_b * p_b - f_seal - f_road
            if s > self.half_stroke:
                force -= self.k_stop * (s - self.half_stroke) + self.d_stop * v
            elif s < -self.half_stroke:
                force -= self.k_stop * (s + self.half_stroke) + self.d_stop * v

            return [
                dp_p, dp_x, dp_a, dp_b,
                v, force / self.mass,
                xd_m, wm * wm * (um - x_m) - 2.0 * zm * wm * xd_m,
                xd_x, wx * wx * (ux - x_x) - 2.0 * zx * wx * xd_x,
                (u1 - c_1) / self.shutoff_tau, (u2 - c_2) / self.shutoff_tau,
                (k_mot * motor_current - pump_torque) / self.motor_j,
                q_aux_relief + q_axt + q_bxt - q_aux,
                speed * math.cos(psi), speed * math.sin(psi), speed * tan_d / self.wheelbase,
            ]

        return f

    @staticmethod
    def wheel_angle(s, r_k):
        """Parallel linkage: delta = asin(s/r_K) for both wheels (the single-track angle)."""
        return np.arcsin(np.clip(s / r_k, -1.0, 1.0))
