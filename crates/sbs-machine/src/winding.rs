//! A coil winding: resistance R and inductance L, driven by a voltage held over each
//! tick. The current follows L·di/dt = V − R·i (DC) with τ = L/R; integrated exactly
//! for a voltage constant over the tick:
//!
//! i ← i + (V/Z − i)·(1 − e^(−Δt/τ)),
//!
//! so the result does not depend on the tick length (a 10 ms τ against a 1 ms tick).
//! On an AC supply V is the rms voltage and Z = √(R² + (ωL)²) the winding's impedance
//! at the supply frequency: the rms current's envelope lags with the same τ (the
//! rms-envelope model the relay circuit has always used, docs/circuits.md).
//!
//! Turn-off (DC, issue 9): once the drive is off (the contact or driver is open, so
//! no voltage is applied, below [`OFF_THRESHOLD_V`]), the current can only go on
//! through what is across the coil: a freewheel diode (clamp = its forward drop,
//! ≈ 0.7 V) or, without one, the contact arc or the driver's clamp (tens of volts).
//! Either holds a constant voltage V_c against the current, L·di/dt = −V_c − R·i, so
//!
//! i(t) = (i₀ + V_c/R)·e^(−t/τ) − V_c/R until it reaches 0 at
//! t₀ = τ·ln((i₀ + V_c/R)/(V_c/R)), then 0 (neither path conducts backwards),
//!
//! again exact per tick. With V_c = 0 it is the plain e^(−t/τ) decay.

/// Below this voltage across it (|V|, V) a winding's drive counts as off and the
/// turn-off clamp, if the winding has one, carries the current. An open contact or
/// driver leaves its coil's nodes floating together in the circuit solve, so the
/// voltage across an undriven coil is 0; 50 mV drives under 3 mA through the 18 Ω
/// valve coil, far below any release current.
pub const OFF_THRESHOLD_V: f64 = 0.05;

/// A winding's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindingParams {
    /// Resistance, Ω (18 Ω for the paper-class 24 V valve coil, circuits/fig5-dc.toml).
    pub resistance_ohm: f64,
    /// Inductance, H (0.18 H: τ = 10 ms, a typical DC valve solenoid).
    pub inductance_h: f64,
    /// Supply frequency, Hz; 0 on DC.
    pub supply_frequency_hz: f64,
    /// The voltage that opposes the current once the drive is off, V (DC only):
    /// the freewheel diode's drop, or the contact arc / driver clamp without one
    /// (the vehicle's `hydraulics.coil_freewheel`, docs/plant.md "Solenoids").
    /// `None`: no turn-off model, the winding follows whatever voltage it is given
    /// (the motor's armature; AC coils, whose rms envelope decays with τ).
    pub turn_off_clamp_v: Option<f64>,
}

impl WindingParams {
    /// 1/Z, S: 1/R on DC, 1/√(R² + (ωL)²) on AC (computed as the relay circuit's
    /// nodal solve computes the coil's conductance, so both agree to the bit).
    pub fn conductance_s(&self) -> f64 {
        if self.supply_frequency_hz > 0.0 {
            let wl = 2.0 * core::f64::consts::PI * self.supply_frequency_hz * self.inductance_h;
            1.0 / libm::sqrt(self.resistance_ohm * self.resistance_ohm + wl * wl)
        } else {
            1.0 / self.resistance_ohm
        }
    }

    /// Time constant τ = L/R, s.
    pub fn tau_s(&self) -> f64 {
        self.inductance_h / self.resistance_ohm
    }
}

/// Resistance of a shorted coil's terminals, Ω: the short and the leads, 0.05 Ω as the
/// circuit simulator's shorted contactor coil (`sbs-circuit`), so a driver or fuse
/// feeding it sees a current hundreds of times the rated one.
pub const SHORTED_COIL_RESISTANCE_OHM: f64 = 0.05;

/// A coil winding's fault (issue 9 item 3; scenario `kind = "coil-open"` /
/// `"coil-short"` on `SA`, `SB`, `V1`, `V2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoilFault {
    /// Healthy.
    #[default]
    None,
    /// Open winding (broken wire, burnt-out turn): no current, no force.
    Open,
    /// Shorted terminals: the drive's current goes through the short
    /// ([`SHORTED_COIL_RESISTANCE_OHM`]), not the turns; the current left in the turns
    /// circulates through the short and decays with the winding's L/R.
    Short,
}

impl CoilFault {
    /// Parse a scenario fault kind: `coil-open`, `coil-short`, or `ok`.
    pub fn parse(kind: &str) -> Option<CoilFault> {
        match kind {
            "ok" => Some(CoilFault::None),
            "coil-open" => Some(CoilFault::Open),
            "coil-short" => Some(CoilFault::Short),
            _ => None,
        }
    }
}

/// Step each winding of `windings` not yet `settled` over `dt_s` with its voltage of
/// `voltages_v`, V, and mark settled those the step left exactly as they were: a fixed
/// point of the update under a held voltage, where every further step changes nothing
/// either. With the voltages held, this gives the windings [`Winding::step`] tick by
/// tick gives them, bit for bit, stepping only the ones still moving (a quiet stretch
/// of the co-simulation, where the drives hold for hundreds of ticks). A slot without a
/// winding counts as settled.
pub fn step_unsettled<const N: usize>(
    windings: &mut [Option<Winding>; N],
    voltages_v: &[f64; N],
    dt_s: f64,
    settled: &mut [bool; N],
) {
    for ((w, v), done) in windings.iter_mut().zip(voltages_v).zip(settled.iter_mut()) {
        match w {
            Some(w) if !*done => {
                let before = *w;
                w.step(dt_s, *v);
                *done = *w == before;
            }
            Some(_) => {}
            None => *done = true,
        }
    }
}

/// A winding and its present current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Winding {
    params: WindingParams,
    g_s: f64,
    tau_s: f64,
    current_a: f64,
    fault: CoilFault,
    /// The current the drive pushes through a shorted coil's terminals, A.
    short_current_a: f64,
    /// The tick length the decay factor was computed for, s, and the factor
    /// 1 − e^(−Δt/τ).
    cached: (f64, f64),
}

impl Winding {
    /// A winding at rest (no current).
    pub fn new(params: WindingParams) -> Self {
        Self {
            params,
            g_s: params.conductance_s(),
            tau_s: params.tau_s(),
            current_a: 0.0,
            fault: CoilFault::None,
            short_current_a: 0.0,
            cached: (f64::NAN, 0.0),
        }
    }

    /// Inject (or clear, with [`CoilFault::None`]) a fault. An open winding loses its
    /// current at once (the arc at the break is not modelled).
    pub fn set_fault(&mut self, f: CoilFault) {
        self.fault = f;
        if f == CoilFault::Open {
            self.current_a = 0.0;
        }
        self.short_current_a = 0.0;
    }

    /// The present fault.
    pub fn fault(&self) -> CoilFault {
        self.fault
    }

    /// The current in the driver (or contact) feeding the winding, A: what a driver
    /// stage's current sense reads. The turns' current when healthy; the short's when
    /// shorted; 0 when open.
    pub fn driver_current_a(&self) -> f64 {
        match self.fault {
            CoilFault::None => self.current_a,
            CoilFault::Open => 0.0,
            CoilFault::Short => self.short_current_a,
        }
    }

    /// Its parameters.
    pub fn params(&self) -> &WindingParams {
        &self.params
    }

    /// Advance `dt_s` with `voltage_v` across the winding (rms on AC). Without
    /// inductance the current follows at once. A non-positive or non-finite `dt_s`
    /// does nothing.
    pub fn step(&mut self, dt_s: f64, voltage_v: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return;
        }
        match self.fault {
            CoilFault::None => {}
            CoilFault::Open => {
                self.current_a = 0.0;
                return;
            }
            CoilFault::Short => {
                // the turns see no voltage: their current decays with L/R
                self.short_current_a = voltage_v / SHORTED_COIL_RESISTANCE_OHM;
                self.current_a *= if self.tau_s > 0.0 {
                    libm::exp(-dt_s / self.tau_s)
                } else {
                    0.0
                };
                return;
            }
        }
        let target_a = self.g_s * voltage_v;
        if self.tau_s > 0.0 {
            if self.cached.0 != dt_s {
                self.cached = (dt_s, 1.0 - libm::exp(-dt_s / self.tau_s));
            }
            match self.params.turn_off_clamp_v {
                Some(clamp_v)
                    if libm::fabs(voltage_v) < OFF_THRESHOLD_V && self.params.supply_frequency_hz <= 0.0 =>
                {
                    self.current_a = self.clamped_decay(clamp_v);
                }
                _ => self.current_a += (target_a - self.current_a) * self.cached.1,
            }
        } else {
            self.current_a = target_a;
        }
    }

    /// The current after the cached tick of decay against a constant `clamp_v` (module doc):
    /// (|i₀| + V_c/R)·e^(−Δt/τ) − V_c/R, and 0 once that would cross zero.
    fn clamped_decay(&self, clamp_v: f64) -> f64 {
        let m = libm::fabs(self.current_a);
        if m == 0.0 {
            return 0.0;
        }
        let floor_a = clamp_v.max(0.0) * self.g_s;
        let decay = 1.0 - self.cached.1;
        let next = (m + floor_a) * decay - floor_a;
        if next > 0.0 {
            libm::copysign(next, self.current_a)
        } else {
            // t₀ = τ·ln((i₀ + V_c/R)/(V_c/R)) ≤ Δt: the current has reached zero
            // inside the tick and stays there.
            0.0
        }
    }

    /// Present current in the turns, A (rms on AC), signed as the voltage: what makes
    /// the armature's force.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stepping_only_the_unsettled_windings_gives_the_windings_of_stepping_them_all() {
        // one coil switched on (rising for tens of ticks), one off at rest, one empty
        // slot: tick by tick against stepping every winding, bit for bit, and the
        // rising one settles (reaches its fixed point) within the run
        let p = WindingParams {
            resistance_ohm: 18.0,
            inductance_h: 0.18,
            supply_frequency_hz: 0.0,
            turn_off_clamp_v: Some(0.7),
        };
        let mut all = [Some(Winding::new(p)), Some(Winding::new(p)), None];
        let mut some = all;
        let v = [24.0, 0.0, 0.0];
        let mut settled = [false; 3];
        let mut settled_at = None;
        for k in 0..3000 {
            for (w, v) in all.iter_mut().zip(v) {
                if let Some(w) = w {
                    w.step(1e-3, v);
                }
            }
            step_unsettled(&mut some, &v, 1e-3, &mut settled);
            assert_eq!(all, some, "tick {k}");
            if settled[0] && settled_at.is_none() {
                settled_at = Some(k);
            }
        }
        assert!(settled[1] && settled[2]);
        let k = settled_at.expect("the rising current reaches its fixed point");
        assert!((100..3000).contains(&k), "{k}");
    }

    const COIL: WindingParams = WindingParams {
        resistance_ohm: 18.0,
        inductance_h: 0.18,
        supply_frequency_hz: 0.0,
        turn_off_clamp_v: None,
    };

    #[test]
    fn current_rises_as_v_over_r_times_one_minus_exp() {
        // i(t) = V/R·(1 − e^(−t·R/L)): 24 V on 18 Ω, 0.18 H (τ = 10 ms)
        let mut w = Winding::new(COIL);
        let (v, r, l) = (24.0, 18.0, 0.18);
        for k in 1..=100 {
            w.step(1e-3, v);
            let t = k as f64 * 1e-3;
            let closed_form = v / r * (1.0 - (-t * r / l).exp());
            assert!(
                (w.current_a() - closed_form).abs() < 1e-12,
                "t = {t}: {}",
                w.current_a()
            );
        }
        // one time constant: 63.2 % of the final 1.333 A
        let mut w = Winding::new(COIL);
        for _ in 0..10 {
            w.step(1e-3, v);
        }
        assert!((w.current_a() / (v / r) - 0.632_120_558).abs() < 1e-9);
    }

    #[test]
    fn the_result_does_not_depend_on_the_tick() {
        let (mut a, mut b) = (Winding::new(COIL), Winding::new(COIL));
        a.step(0.02, 24.0);
        for _ in 0..20 {
            b.step(1e-3, 24.0);
        }
        assert!((a.current_a() - b.current_a()).abs() < 1e-12);
        // and decays back with the same law
        let i0 = a.current_a();
        a.step(0.01, 0.0);
        assert!((a.current_a() - i0 * (-1.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn on_ac_the_rms_current_settles_at_v_over_the_impedance() {
        let ac = WindingParams {
            supply_frequency_hz: 50.0,
            ..COIL
        };
        let z = (18.0f64.powi(2) + (2.0 * std::f64::consts::PI * 50.0 * 0.18).powi(2)).sqrt();
        assert!((z - 59.34).abs() < 0.01, "{z}"); // ωL = 56.5 Ω dominates
        let mut w = Winding::new(ac);
        w.step(1.0, 24.0); // 100 τ
        assert!((w.current_a() - 24.0 / z).abs() < 1e-12);
    }

    #[test]
    fn no_inductance_follows_at_once_and_a_bad_step_does_nothing() {
        let mut w = Winding::new(WindingParams {
            inductance_h: 0.0,
            ..COIL
        });
        w.step(1e-3, 9.0);
        assert_eq!(w.current_a(), 0.5);
        w.step(f64::NAN, 24.0);
        w.step(0.0, 24.0);
        assert_eq!(w.current_a(), 0.5);
    }

    /// Time for the current to fall from `i0` to `i1` against a clamp `vc` (closed
    /// form, L·di/dt = −vc − R·i): τ·ln((i0 + vc/R)/(i1 + vc/R)).
    fn fall_time_s(i0: f64, i1: f64, vc: f64) -> f64 {
        let (r, l) = (18.0, 0.18);
        l / r * ((i0 + vc / r) / (i1 + vc / r)).ln()
    }

    /// Energise to the steady V/R, switch off, and step `dt` until the current is at
    /// or below `i_rel`: the first tick end at which it is, s.
    fn measured_fall_s(vc: f64, i_rel: f64, dt: f64) -> (f64, Winding) {
        let mut w = Winding::new(WindingParams {
            turn_off_clamp_v: Some(vc),
            ..COIL
        });
        w.step(1.0, 24.0); // 100 τ: steady 24/18 A
        let mut t = 0.0;
        while w.current_a() > i_rel {
            w.step(dt, 0.0);
            t += dt;
            assert!(t < 1.0, "never fell");
        }
        (t, w)
    }

    #[test]
    fn release_delay_through_a_freewheel_diode_is_tau_ln_of_the_diode_shifted_ratio() {
        // 1.333 A → 0.375 A through a 0.7 V diode: τ·ln((I0 + Vd/R)/(Irel + Vd/R))
        let (i0, irel, vd) = (24.0 / 18.0, 0.375, 0.7);
        let expect = fall_time_s(i0, irel, vd);
        assert!((expect - 0.011_985).abs() < 1e-5, "{expect}"); // ≈ 1.2 τ
        let (t, _) = measured_fall_s(vd, irel, 1e-6);
        assert!((t - expect).abs() <= 1e-6, "{t} vs {expect}");
        // exact per tick: one 5 ms tick lands on the closed form
        let mut w = Winding::new(WindingParams {
            turn_off_clamp_v: Some(vd),
            ..COIL
        });
        w.step(1.0, 24.0);
        w.step(0.005, 0.0);
        let closed = (i0 + vd / 18.0) * (-0.5f64).exp() - vd / 18.0;
        assert!((w.current_a() - closed).abs() < 1e-12);
    }

    #[test]
    fn without_a_diode_the_clamp_collapses_the_current_several_times_faster() {
        let (i0, irel, vc) = (24.0 / 18.0, 0.375, 50.0);
        let expect = fall_time_s(i0, irel, vc);
        let (t, w) = measured_fall_s(vc, irel, 1e-6);
        assert!((t - expect).abs() <= 1e-6, "{t} vs {expect}");
        let (t_diode, _) = measured_fall_s(0.7, irel, 1e-6);
        assert!(t_diode / t > 4.0, "diode {t_diode} s, clamp {t} s");
        // it reaches zero at t0 = τ·ln((i0 + Vc/R)/(Vc/R)) and stays there (no reverse)
        let t0 = fall_time_s(i0, 0.0, vc);
        let mut w2 = w;
        let mut t2 = t;
        while w2.current_a() > 0.0 {
            w2.step(1e-6, 0.0);
            t2 += 1e-6;
        }
        assert!((t2 - t0).abs() <= 1e-6, "{t2} vs {t0}");
        w2.step(0.1, 0.0);
        assert_eq!(w2.current_a(), 0.0);
        // a single long tick gets there too, and a negative current mirrors
        let mut w3 = Winding::new(WindingParams {
            turn_off_clamp_v: Some(vc),
            ..COIL
        });
        w3.step(1.0, -24.0);
        w3.step(0.5 * t0, 0.0);
        let closed = -((i0 + vc / 18.0) * (-0.5 * t0 / 0.01f64).exp() - vc / 18.0);
        assert!((w3.current_a() - closed).abs() < 1e-12);
        w3.step(t0, 0.0);
        assert_eq!(w3.current_a(), 0.0);
    }

    #[test]
    fn a_driven_coil_and_an_ac_coil_ignore_the_turn_off_clamp() {
        let clamped = WindingParams {
            turn_off_clamp_v: Some(50.0),
            ..COIL
        };
        let (mut a, mut b) = (Winding::new(clamped), Winding::new(COIL));
        for v in [24.0, 24.0, 6.0, 6.0, 0.5] {
            a.step(1e-3, v);
            b.step(1e-3, v);
        }
        assert_eq!(a.current_a(), b.current_a());
        let ac = |c| WindingParams {
            supply_frequency_hz: 50.0,
            turn_off_clamp_v: c,
            ..COIL
        };
        let (mut a, mut b) = (Winding::new(ac(Some(50.0))), Winding::new(ac(None)));
        for v in [24.0, 0.0, 0.0] {
            a.step(1e-3, v);
            b.step(1e-3, v);
        }
        assert_eq!(a.current_a(), b.current_a());
    }

    #[test]
    fn an_open_coil_carries_nothing_and_a_shorted_one_loses_its_turns_current_with_l_over_r() {
        let p = WindingParams {
            resistance_ohm: 18.0,
            inductance_h: 0.18,
            supply_frequency_hz: 0.0,
            turn_off_clamp_v: None,
        };
        let mut w = Winding::new(p);
        for _ in 0..200 {
            w.step(1e-3, 24.0);
        }
        let i0 = w.current_a();
        assert!((i0 - 24.0 / 18.0).abs() < 1e-3, "{i0}");
        let mut open = w;
        open.set_fault(CoilFault::Open);
        open.step(1e-3, 24.0);
        assert_eq!((open.current_a(), open.driver_current_a()), (0.0, 0.0));
        // shorted while fed: the driver sees V/R_short, the turns decay as e^(−t/τ)
        let mut short = w;
        short.set_fault(CoilFault::Short);
        for _ in 0..10 {
            short.step(1e-3, 24.0);
        }
        let want = i0 * (-10e-3 / 0.01f64).exp();
        assert!(
            (short.current_a() - want).abs() < 1e-9 * i0,
            "{} vs {want}",
            short.current_a()
        );
        assert!((short.driver_current_a() - 24.0 / SHORTED_COIL_RESISTANCE_OHM).abs() < 1e-9);
        // cleared: healthy again
        short.set_fault(CoilFault::None);
        short.step(1e-3, 24.0);
        assert!(short.driver_current_a() > short.current_a() * 0.999 && short.current_a() > 0.0);
        assert_eq!(CoilFault::parse("coil-short"), Some(CoilFault::Short));
        assert_eq!(CoilFault::parse("welded"), None);
    }
}
