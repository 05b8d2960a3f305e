//! Every parameter of the ECU in one struct, with units, defaults and sources.

use sbs_control::COILS;

/// The ECU's parameters. Every field carries its unit in its name; each default says
/// where it comes from (the paper, DESIGN.md §4, the project's default tractor
/// `vehicles/mf135.toml` and circuits `fig5-dc` / `fig8-auxiliary`, or "assumed" with
/// the reason it is plausible). A vehicle file's `[ecu]` section sets any of them
/// (keys in [`crate::keys`], file units in the key names); the defaults are the
/// paper's tractor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcuParams {
    /// The fixed task period, s. 1 ms: the co-simulation's logic step, fast against
    /// the 10 ms coil L/R and the 1.5 ms photo-sensor response (DESIGN.md §4), and an
    /// ordinary period for a valve-driver task on a Cortex-M class board (assumed).
    pub tick_s: f64,

    // ---- coil drivers -------------------------------------------------------------
    /// Nominal winding resistance of each coil, Ω, indexed by `Coil`: 18 Ω for every
    /// coil (the 24 V valve coils of `circuits/fig5-dc.toml` and the auxiliary coils
    /// and shut-off solenoids of `circuits/fig8-auxiliary.toml`). The expected current
    /// of a driven coil is drive × supply / R.
    pub coil_resistance_ohm: [f64; COILS],
    /// Time a coil's command (and its supply) must be steady before its current is
    /// judged, s: 50 ms = 5 L/R time constants of the 10 ms valve coil (fig5-dc.toml),
    /// when the current is within 1 % of its final value.
    pub coil_settle_s: f64,
    /// A driven coil carrying less than this fraction of its expected current is open
    /// (broken wire, connector off). 0.5: far below the 1.0 an intact coil settles at,
    /// far above the 0 of an open circuit (assumed; a ±20 % resistance spread over
    /// temperature stays clear of it).
    pub coil_open_fraction: f64,
    /// A driven coil carrying more than this fraction of its expected current is
    /// shorted (turns or terminals bridged). 1.5 (assumed: a copper winding cooled from
    /// 20 °C to −40 °C draws about 1.3× its nominal current, a short far more).
    pub coil_short_fraction: f64,
    /// A coil commanded off carrying more than this fraction of the current it would
    /// draw on the present supply has a driver stuck on (a shorted output stage). 0.25
    /// (assumed): below the coil's pull-in, above any measurement offset.
    pub coil_stuck_on_fraction: f64,
    /// Current above which a coil's armature has pulled fully, A: √0.5 × 1.25 A ≈
    /// 0.88 A, the plant's full-travel point (docs/plant.md: travel starts at 50 % and
    /// is full at 71 % of the rated 1.25 A). A drive counts as steering (for the return
    /// time budget) only while its current is above this.
    pub coil_pull_current_a: f64,
    /// Current below which a released coil counts as released, A, for the interlock
    /// between S-A and S-B: 0.2 A, well below the 0.625 A where the armature starts to
    /// move (docs/plant.md), so the two coils never pull at once.
    pub coil_release_current_a: f64,
    /// Dead time between releasing one direction's coil and driving the other, s:
    /// 5 ms (assumed: a few ticks, so that a released coil's current is below
    /// `coil_release_current_a` on two successive samples).
    pub interlock_dead_time_s: f64,
    /// Fast decay: a released coil is driven with the reverse supply voltage until its
    /// current falls below `coil_release_current_a`, which cuts the L/R tail (from the
    /// 1.33 A of a 24 V / 18 Ω coil to the 0.88 A full-pull point in τ·ln(2.66/2.21) ≈
    /// 1.9 ms instead of τ·ln(1.33/0.88) ≈ 4.1 ms). An H-bridge or a
    /// zener-clamped low-side driver does this on a real board; the reverse voltage is
    /// the supply's own, within the coil's rating. False = plain freewheeling.
    pub fast_decay: bool,

    /// Pre-excitation current, A: while a switch's stop tongue is open and its start
    /// tongue not yet closed (the lever on its way through the third step), the coil of
    /// that direction is driven to this current, so that the start tongue's closing finds
    /// it part-charged and the armature picks up sooner. 0.5 A: 40 % of the rated 1.25 A
    /// and 57 % of the armature's 0.875 A pick-up (docs/plant.md, "Solenoids"), so the
    /// spool cannot move (assumed margin for the pick-up's spread: a coil whose pick-up is
    /// 30 % under nominal still does not pull). Driven from the supply until the measured
    /// current reaches it (4.7 ms from rest), then held open-loop at the duty I·R/V of
    /// the measured supply. Power 0.5² × 18 Ω = 4.5 W, a sixth of the rated
    /// 28 W, for at most `preexcite_max_s`. 0 = no pre-excitation.
    pub preexcite_current_a: f64,
    /// Longest pre-excitation after the stop tongue opened, s: 0.1 s. The default lever
    /// crosses from the stop tongue (3 mm) to the start tongue (6 mm) in 15 ms
    /// (circuits/fig5-dc.toml, 0.2 mm/ms); a driver who rests at the third step (hold)
    /// for longer ends it, so a hold does not heat the coil (assumed: 6× the crossing).
    pub preexcite_max_s: f64,
    /// Drive level of the peak phase, × the coil's supply: 2.0, the board's boost rail
    /// (48 V from the 24 V bus, as solenoid and injector drivers overexcite their coils;
    /// `sbs_ecu::hal::BoostRail`, the example firmware's PD15). It takes the coil from
    /// the 0.5 A pre-excitation to the 0.875 A pick-up in τ·ln(2.17/1.79) = 1.9 ms
    /// instead of 6.0 ms at 24 V, which brings the response to issue 10's 50 ms
    /// (docs/ecu.md, "Response"); the peak ends at `peak_current_a` (under the rated
    /// 1.25 A) and after `peak_max_s`. 1.0 = a board without a boost rail.
    pub peak_duty: f64,
    /// Longest peak phase at `peak_duty`, s: 10 ms (one L/R time constant of the 10 ms
    /// coil, fig5-dc.toml; with a 2× boost the current reaches `peak_current_a` in
    /// 5 ms from rest). Bounds the time a boost voltage is across the coil: after it the
    /// coil is driven from the supply itself until its current reaches
    /// `peak_current_a`, and only then held.
    pub peak_max_s: f64,
    /// The peak phase ends when the coil's current reaches this, A: 1.0 A, above the
    /// 0.88 A full-travel point with margin (the armature has picked up) and under the
    /// rated 1.25 A, so a boost never drives the coil over its rated current.
    pub peak_current_a: f64,
    /// Hold current, A, once the peak phase has ended: 0.625 A = 50 % of the rated
    /// 1.25 A, 1.67× the armature's 0.375 A drop-out (docs/plant.md), the usual
    /// peak-to-hold ratio of 2:1 of peak-and-hold valve drivers (assumed). The hold
    /// dissipates 0.625² × 18 Ω = 7 W instead of the full drive's 32 W, and the
    /// released coil falls from 0.625 A to the drop-out in 1.4 ms with fast decay instead
    /// of 4.5 ms from 1.33 A: the stop after a release is shorter. 0 = no hold phase
    /// (full drive while driven, the relays' behaviour).
    pub hold_current_a: f64,

    // ---- power-up self-test -----------------------------------------------------------
    /// Length of each coil's continuity pulse at power-up, s: 3 ms. A healthy coil
    /// (18 Ω, 10 ms) reaches 1.33 A·(1 − e^(−0.3)) = 0.35 A, well under the 0.875 A
    /// pick-up, so nothing moves; an open coil reads 0, a short the supply over the
    /// leads.
    pub selftest_pulse_s: f64,
    /// After a pulse, time allowed for the current to decay (fast decay) before the next
    /// coil's pulse, s: 7 ms (the 0.35 A fall under the 0.2 A release in ≈ 1 ms with
    /// reverse drive; margin). Each coil's slot is pulse + gap = 10 ms, six coils 60 ms:
    /// the self-test's length.
    pub selftest_gap_s: f64,
    /// At the pulse's end, a coil carrying less than this fraction of V/R is open: 0.1
    /// (a healthy coil's 3 ms reading is 0.26 of V/R at τ = 10 ms, and stays above 0.1
    /// for any τ up to 28 ms; assumed, for the winding class of fig5-dc.toml). Over
    /// `coil_short_fraction` × V/R is a short.
    pub selftest_open_fraction: f64,

    // ---- motion supervision with a WAS ------------------------------------------------
    /// With no steering coil driven (and the coast time past), the WAS moving further
    /// than this from where the wheels came to rest is unintended steering (E87), rad:
    /// 1° (assumed: ten times the WAS's 0.1° noise, five times the 0.2° the valve's
    /// leakage drifts in 5 s, docs/ecu.md; a spool stuck open covers it in ≈ 20 ms at
    /// 61 °/s).
    pub unintended_angle_rad: f64,
    /// A valve coil driven and pulled this long while the WAS moved less than
    /// `stuck_angle_rad` is a spool stuck (E88), s: 0.15 s (the healthy valve moves the
    /// wheels 0.5° within 30 ms of the drive, docs/ecu.md "Response"; fivefold).
    /// Without a WAS the same time bounds a main coil pulled while the ring stays in
    /// the window it must leave: P3's from centre (2.5 mm, 18 ms at the 137 mm/s full
    /// rod speed plus the spool's ≈ 17 ms opening, `p3_leave_timeout_s`) or a limit
    /// sensor's in a return (at most the 5 mm window, 36 ms): over four times either.
    pub stuck_detect_s: f64,
    /// Least motion a driven, pulled coil must give within `stuck_detect_s`, rad: 0.5°
    /// (the response's threshold, DESIGN.md / issue 10; five times the WAS's noise).
    pub stuck_angle_rad: f64,

    // ---- supply ---------------------------------------------------------------------
    /// Below this main supply voltage the supply is under-voltage, V: 18 V, 75 % of the
    /// 24 V system (the lower bound of a 24 V vehicle system's operating range in the
    /// ISO 16750-2 class; assumed for this machine). Coil currents are not judged then.
    pub undervoltage_v: f64,
    /// How long the supply must stay under-voltage before the code is latched, s:
    /// 10 ms (assumed: a cranking dip or a contact bounce of a few ms is ignored, the
    /// 50 ms dropout of `scenarios/supply-interruption.toml` is caught).
    pub undervoltage_detect_s: f64,
    /// A main supply under-voltage lasting this long hands steering to the auxiliary
    /// circuit (its own supply, Fig 8), s: 0.2 s (assumed: four times the 50 ms dropout
    /// of `supply-interruption`, which is ridden through and finished on the main
    /// circuit; a supply that stays away is a lost main circuit).
    pub supply_failover_s: f64,

    // ---- switches -------------------------------------------------------------------
    /// How long a switch may show its start tongue closed while its stop tongue is
    /// also closed before it is declared inconsistent, s: 20 ms (assumed: longer than
    /// the contact bounce of a push button, typically 1–10 ms, shorter than a driver's
    /// press). On a staggered switch (Fig 5, "third step") the stop tongue always opens
    /// before the start tongue closes, so both closed is a stuck contact.
    pub switch_inconsistent_detect_s: f64,

    // ---- return to straight ---------------------------------------------------------
    /// Longest automatic return the ECU drives, s: 1.4 s, 1.3× the 1.07 s a return from
    /// the left limit (62.7°) takes on the default tractor (`return_time_s` of
    /// `turn-and-return`, crates/sbs-sim/tests/golden/summaries.toml). A return that
    /// lasts longer has missed the centre sensor.
    pub return_timeout_s: f64,
    /// The return time budget, from dead reckoning: a return may last this multiple of
    /// the time the wheels were driven away from centre (both counted while the coil
    /// has pulled, on the main circuit's time scale), plus `return_budget_margin_s`.
    /// 1.1: turn and return speeds are equal on the default tractor (both 7.75 L/min
    /// through a double-rod cylinder, docs/plant.md); 10 % covers a return against the
    /// road's aligning load (assumed).
    pub return_budget_ratio: f64,
    /// Fixed margin of the return budget, s: 50 ms, the time the spool needs to open
    /// and the flow to build (≈ 17 ms, docs/plant.md) plus the sensors' 1.5 ms and the
    /// coil's pull-in, with room to spare (assumed).
    pub return_budget_margin_s: f64,
    /// Time to drive from centre to either limit, s, on the main circuit: 1.0 s (the
    /// default tractor reaches 60° 0.997 s after S-A is energised, docs/plant.md). The
    /// return budget after a limit sensor has been seen.
    pub limit_travel_s: f64,
    /// Speed of the auxiliary circuit over the main one's, for the dead reckoning:
    /// 0.40. The pumps' ratings give 0.58 (4.5 L/min over 7.75 L/min, docs/plant.md,
    /// "auxiliary"), but the aux motor-pump is not pressure compensated: at standstill,
    /// against the tyres' scrub torque, it slows to ≈ 26°/s against the main circuit's
    /// ≈ 60°/s (0.43, measured on the default tractor in
    /// `the_aux_return_after_a_supply_dropout_reaches_centre`, found by `sbs hazards
    /// search`). With 0.58 the return budget ran out ≈ 8° short of centre. The ratio
    /// is taken below the measured one so that a return on the aux circuit is never
    /// cut short; a blind P3 is still caught by the opposite limit sensor.
    pub aux_speed_ratio: f64,
    /// After a drive stops, the wheels coast this long; a P3 edge within it is the
    /// drive's motion, later it is motion without a command, s: 0.1 s (the wheels stop
    /// within ≈ 30 ms of the coil being released, docs/simulation.md; tripled).
    pub coast_s: f64,
    /// Longest time a drive away from centre may leave P3 seeing the ring, s: 0.3 s.
    /// The ring leaves P3's 5 mm window (4 mm ring + 1 mm beam, mf135.toml) after
    /// 2.5 mm, 18 ms at the 137 mm/s full rod speed (docs/simulation.md), 32 ms on the
    /// auxiliary circuit; tenfold.
    pub p3_leave_timeout_s: f64,

    // ---- main supply of steering ----------------------------------------------------
    /// Main-line pressure below which the main pump has failed, Pa: 5 bar (assumed: a
    /// running pump against the closed-centre valve stands at the 130 bar relief
    /// setting, steering at the load pressure, tens of bar on the default tractor; a
    /// stopped pump or a burst line at 0). Used only when a pressure signal is fitted.
    pub min_main_pressure_pa: f64,
    /// How long the pressure must stay below `min_main_pressure_pa` while the engine
    /// runs before the main circuit is declared lost, s: 50 ms (assumed: longer than a
    /// pressure dip at a valve switching, short enough for the 100 ms failover issue 10
    /// asks).
    pub pressure_lost_detect_s: f64,
    /// After the engine starts, the pump needs this long to build pressure before a low
    /// pressure counts as lost, and before the main circuit takes over from the
    /// auxiliary one again, s: 0.5 s (assumed: the default tractor's line fills in
    /// tens of ms, an engine runs up in a few hundred).
    pub engine_start_grace_s: f64,

    // ---- wheel-angle sensor (WAS), when fitted ------------------------------------
    /// Limit angle, rad, where a turn is stopped with a WAS: 60° (the paper's tractor's
    /// limit, where mf135.toml places the leading edge of P1's and P2's windows).
    pub limit_angle_rad: f64,
    /// A WAS reading beyond this magnitude is out of range, rad: 70° (assumed: beyond
    /// the 62.7° the wheels reach at the cylinder's usable travel, short of anything a
    /// healthy sensor reads).
    pub was_range_rad: f64,
    /// The stopping delay of a return, s: the time from releasing a coil while the
    /// wheels move towards centre to the wheels standing still, which times the
    /// measured rate to give the stopping distance (the coil's fast decay to the
    /// armature's drop-out at 30 % of rated current, the spool recentring, the moving
    /// mass). 19 ms: on the default tractor with the WAS (`mf135-was`) and the coil held
    /// at `hold_current_a` (which shortens the release by ≈ 3 ms against the full
    /// drive's 23 ms), chosen from 19/20/21 ms as the one that centres
    /// `turn-and-return`, its mirror and `hold` closest (−0.04°, +0.14°, +0.05°;
    /// pinned by `was_centring_on_the_tractor_meets_issue_10s_targets` in
    /// crates/sbs-sim/tests/ecu.rs). Learned from each return afterwards.
    pub stop_delay_s: f64,
    /// The stopping delay of a turn stopped at the limit, s, as `stop_delay_s` but for
    /// a stop away from centre, against the rate as the WAS tracker measures it: 23 ms
    /// on `mf135-was` with the hold phase (27 ms with the full drive: the wheels run on
    /// 19 ms, 1.69° at 89 °/s near the lock; the
    /// angle rate climbs from 50 to 90 °/s on the way there, so the tracked rate lags
    /// the true one and the delay against it is longer; tuned so that both limits land
    /// within 0.3° of 60° in `was_centring_on_the_tractor_meets_issue_10s_targets`).
    /// Learned from each limit stop.
    pub limit_stop_delay_s: f64,
    /// Gain of the alpha-beta tracker that follows the WAS's samples: each new sample
    /// moves the angle estimate by this fraction of its residual (the rate gain β
    /// follows from it, [`EcuParams::was_beta`]). 0.5 (assumed, the usual middle of
    /// the tracker's range): with the 0.1° noise of `mf135-was` the steady-state
    /// noise is ≈ 0.064° on the angle and ≈ 2 °/s on the rate at 100 Hz (the
    /// tracker's closed-form variance ratios), ≈ 0.1° on the anticipated stop, and the
    /// estimate settles within about five samples after the wheels start.
    pub was_alpha: f64,
    /// A WAS reading unchanged for longer than this means the wheels stand still (a
    /// noiseless sensor repeats its value), and the rate is filtered towards zero, s:
    /// 30 ms (assumed: three samples of the 100 Hz sensor of `mf135-was`). The rate
    /// is then zero and the angle the repeated reading.
    pub was_still_s: f64,
    /// The WAS reading is extrapolated at the filtered rate for at most this age of
    /// its last sample, s: 20 ms (twice the 10 ms sample period of `mf135-was`; a
    /// sensor that stops updating is not extrapolated further).
    pub was_extrapolate_s: f64,
    // ---- guidance command channel -----------------------------------------------
    /// The pre-shared key of the guidance channel's HMAC-SHA256, 32 bytes. The default
    /// is the simulation's own, public key (`sbs-sim` signs its scenario streams with
    /// the ECU's key): a real installation provisions a secret key per vehicle.
    pub guidance_key: [u8; crate::guidance::GUIDANCE_KEY_LEN],
    /// With no valid guidance message for this long, guidance ends (the wheels hold,
    /// the lever steers, E95), s: 0.2 s, the timeout issue 10 asks for ("as commercial
    /// guidance interfaces use"), ten messages of a 50 Hz stream.
    pub guidance_timeout_s: f64,
    /// A message whose timestamp is older than this is stale and rejected, s: 0.1 s
    /// (assumed: half the timeout, so a delayed message cannot keep a dead stream
    /// alive; five periods of a 50 Hz stream).
    pub guidance_max_age_s: f64,
    /// A message stamped further ahead of the ECU's clock than this is rejected, s:
    /// 5 ms (assumed: the synchronisation error allowed between the two clocks).
    pub guidance_max_lead_s: f64,
    /// In guidance, a correction starts when the wheels are further than this from
    /// the target, rad: 0.5° (assumed: above the WAS tracker's ≈ 0.06° noise and the
    /// ≈ 0.2° a stop lands off its anticipated angle, so a reached target does not
    /// chatter the valve; half the 1° overshoot issue 10 allows).
    pub guidance_deadband_rad: f64,

    /// With a WAS, the wheels count as off centre (an automatic return is due) beyond
    /// this angle, rad: 0.3° (the centring target; the hold drift over 5 s is
    /// below 0.2°, so a held centre does not re-trigger).
    pub centre_band_rad: f64,
    /// With a WAS, P3 seeing the ring while the WAS reads more than this from centre is
    /// implausible, rad: 3° (P3's ±2.5 mm window is ±0.93° at r_K = 0.155 m,
    /// mf135.toml; margin for the sensor's tolerance, assumed).
    pub p3_plausible_rad: f64,

    // ---- centring trim with a WAS ---------------------------------------------------
    /// With a WAS, the lever released and the wheels at rest after a drive (`coast_s`
    /// past), a rest further than this from centre is trimmed by a short pulse of the
    /// valve towards centre, rad: 0.2° (issue 10's 0.3° centring target less a margin;
    /// three times the WAS tracker's ≈ 0.064° steady noise, so a centred stop does not
    /// trigger it). A return's anticipated stop lands within ≈ 1° after a short or
    /// interrupted return (the tracked rate lags a drive of a few tens of ms), which
    /// the trim removes (docs/ecu.md, "Centring trim"). 0 = no trim.
    pub trim_threshold_rad: f64,
    /// A rest further than this from centre is not trimmed, rad: 3° (a return ends
    /// within ≈ 1° of centre; further out the wheels were stopped on purpose, by a
    /// timeout or a fault, and a pulse on a guess is not the ECU's to give; P3's
    /// plausibility window, `p3_plausible_rad`).
    pub trim_max_rad: f64,
    /// Trim pulses that may miss (take less than a quarter of the error out: no motion,
    /// or an overshoot past centre) before the trim gives up until the driver steers
    /// again: 3 (assumed: a noisy or offset WAS, or a valve that does not move, cannot
    /// make the valve hunt; pulses that make progress do not count, and at most eight
    /// pulses follow one command whatever they achieve).
    pub trim_tries: f64,
    /// The wheel angle a trim pulse moves per second of its on-time after the coil has
    /// pulled, rad/s, which sizes the first pulse: 200 °/s (measured on `mf135-was`:
    /// pulses of 1, 2 and 3 ms after the pull move the wheels 0.14°, 0.37° and 0.63°;
    /// far more than the open valve's 60 °/s because the spool runs on after the
    /// release and each millisecond of drive carries it further past its overlap).
    /// Each trim's measured step replaces it (at most threefold a time). The pulse is
    /// whole ticks: the smallest, one tick, moves ≈ 0.14° on the default tractor.
    pub trim_gain_rad_per_s: f64,
    /// The rest angle a trim is decided on is the mean of the WAS's raw readings over
    /// this long after the coast, s: 0.1 s (ten samples of the 100 Hz sensor of
    /// `mf135-was`, whose 0.1° noise the mean cuts to ≈ 0.03°, a seventh of the
    /// threshold; the tracker's estimate keeps ≈ 0.064° and single readings reach
    /// 0.2° off).
    pub trim_average_s: f64,
    /// The fraction of the error a trim pulse aims to take out: 0.7 (assumed: a pulse
    /// that undershoots lands on the same side and the next one finishes; one that
    /// overshoots would have to come back).
    pub trim_aim: f64,
}

impl EcuParams {
    /// The WAS tracker's rate gain β = α²/(2 − α) (the Benedict–Bordner choice for an
    /// alpha-beta tracker, which balances noise against the lag after a change of
    /// speed; 1/6 at α = 0.5).
    pub fn was_beta(&self) -> f64 {
        self.was_alpha * self.was_alpha / (2.0 - self.was_alpha)
    }
}

impl Default for EcuParams {
    fn default() -> Self {
        Self {
            tick_s: 1e-3,
            coil_resistance_ohm: [18.0; COILS],
            coil_settle_s: 0.05,
            coil_open_fraction: 0.5,
            coil_short_fraction: 1.5,
            coil_stuck_on_fraction: 0.25,
            coil_pull_current_a: 0.88,
            coil_release_current_a: 0.2,
            interlock_dead_time_s: 0.005,
            fast_decay: true,
            preexcite_current_a: 0.5,
            preexcite_max_s: 0.1,
            peak_duty: 2.0,
            peak_max_s: 0.01,
            peak_current_a: 1.0,
            hold_current_a: 0.625,
            selftest_pulse_s: 0.003,
            selftest_gap_s: 0.007,
            selftest_open_fraction: 0.1,
            unintended_angle_rad: 1.0_f64.to_radians(),
            stuck_detect_s: 0.15,
            stuck_angle_rad: 0.5_f64.to_radians(),
            undervoltage_v: 18.0,
            undervoltage_detect_s: 0.01,
            supply_failover_s: 0.2,
            switch_inconsistent_detect_s: 0.02,
            return_timeout_s: 1.4,
            return_budget_ratio: 1.1,
            return_budget_margin_s: 0.05,
            limit_travel_s: 1.0,
            aux_speed_ratio: 0.40,
            coast_s: 0.1,
            p3_leave_timeout_s: 0.3,
            min_main_pressure_pa: 5e5,
            pressure_lost_detect_s: 0.05,
            engine_start_grace_s: 0.5,
            limit_angle_rad: 60.0_f64.to_radians(),
            was_range_rad: 70.0_f64.to_radians(),
            stop_delay_s: 0.019,
            limit_stop_delay_s: 0.023,
            was_alpha: 0.5,
            was_still_s: 0.03,
            was_extrapolate_s: 0.02,
            guidance_key: *b"sbs-sim public guidance test key",
            guidance_timeout_s: 0.2,
            guidance_max_age_s: 0.1,
            guidance_max_lead_s: 0.005,
            guidance_deadband_rad: 0.5_f64.to_radians(),
            centre_band_rad: 0.3_f64.to_radians(),
            p3_plausible_rad: 3.0_f64.to_radians(),
            trim_threshold_rad: 0.2_f64.to_radians(),
            trim_max_rad: 3.0_f64.to_radians(),
            trim_tries: 3.0,
            trim_gain_rad_per_s: 200.0_f64.to_radians(),
            trim_average_s: 0.1,
            trim_aim: 0.7,
        }
    }
}
