//! Kinematic single-track (bicycle) vehicle: rear axle reference point, no tyre slip.
//!
//! ẋ = V·cos ψ, ẏ = V·sin ψ, ψ̇ = V·tan δ / L, so a constant δ drives a circle of
//! radius L / tan δ about a centre on the rear axle line.

/// Vehicle pose on the ground plane (X east/forward at start, Y left).
///
/// Steps are batched: the distance and the heading change of up to 16 steps (or
/// 1 mrad of turn) are summed and then applied as one arc of constant curvature.
/// The heading is exact (trapezoidal sum of V·κ·dt); the position treats the
/// curvature as constant over the batch (≈ 1.6 ms at the plant's 1e-4 s), which is
/// exact on a circle and second order otherwise. The accessors always include the
/// pending part, so the pose is never stale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    x: f64,
    y: f64,
    heading: f64,
    cos_h: f64,
    sin_h: f64,
    pending_dist: f64,
    pending_turn: f64,
    pending_steps: u32,
}

impl Default for VehicleState {
    fn default() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }
}

/// Rotate (c, s) by a small angle a with a 6th-order Taylor series (error < a⁷/5040,
/// i.e. round-off for |a| ≲ 1e-3 rad), avoiding sin/cos.
#[inline]
fn rotate(c: f64, s: f64, a: f64) -> (f64, f64) {
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = 1.0 / 720.0;
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    let a2 = a * a;
    let ca = 1.0 - a2 * (0.5 - a2 * (C4 - a2 * C6));
    let sa = a * (1.0 - a2 * (S3 - a2 * S5));
    (c * ca - s * sa, s * ca + c * sa)
}

/// Steps per batch at most.
const BATCH_STEPS: u32 = 16;
/// Heading change per batch at most, rad (the small-angle series' range).
const BATCH_TURN: f64 = 1.0e-3;

impl VehicleState {
    /// A pose.
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            x: x_m,
            y: y_m,
            heading: heading_rad,
            cos_h: libm::cos(heading_rad),
            sin_h: libm::sin(heading_rad),
            pending_dist: 0.0,
            pending_turn: 0.0,
            pending_steps: 0,
        }
    }

    /// Rear-axle centre X, m.
    pub fn x_m(&self) -> f64 {
        self.settled().x
    }

    /// Rear-axle centre Y, m.
    pub fn y_m(&self) -> f64 {
        self.settled().y
    }

    /// Rear-axle centre (X, Y), m: [`Self::x_m`] and [`Self::y_m`] with the pending
    /// batch applied once.
    pub fn position_m(&self) -> (f64, f64) {
        let s = self.settled();
        (s.x, s.y)
    }

    /// Heading ψ, rad, + = counter-clockwise (left).
    pub fn heading_rad(&self) -> f64 {
        self.heading + self.pending_turn
    }

    /// The pose with the pending batch applied: an arc of length `pending_dist`
    /// turning by `pending_turn`.
    fn settled(&self) -> Self {
        let (d, t) = (self.pending_dist, self.pending_turn);
        if d == 0.0 && t == 0.0 {
            return *self;
        }
        let mut out = *self;
        out.pending_dist = 0.0;
        out.pending_turn = 0.0;
        out.pending_steps = 0;
        if t == 0.0 {
            out.x += d * self.cos_h;
            out.y += d * self.sin_h;
        } else if libm::fabs(t) <= 2.0 * BATCH_TURN {
            let (c0, s0) = (self.cos_h, self.sin_h);
            let (c1, s1) = rotate(c0, s0, t);
            // The chord runs along (u0 + u1)/2, of length cos(t/2); the chord is
            // d·sinc(t/2) long, so the move is (u0 + u1)/2 · d·tan(b)/b, b = t/2.
            const T3: f64 = 1.0 / 3.0;
            const T5: f64 = 2.0 / 15.0;
            let b2 = 0.25 * t * t;
            let f = 0.5 * d * (1.0 + b2 * (T3 + b2 * T5));
            out.x += f * (c0 + c1);
            out.y += f * (s0 + s1);
            // Keep the unit vector on the circle (first-order Newton step).
            let n = 1.5 - 0.5 * (c1 * c1 + s1 * s1);
            out.cos_h = c1 * n;
            out.sin_h = s1 * n;
            out.heading += t;
        } else {
            // A long step (not the plant's): exact trigonometry.
            let mid = self.heading + 0.5 * t;
            let chord = d * libm::sin(0.5 * t) / (0.5 * t);
            let (x, y) = (out.x + chord * libm::cos(mid), out.y + chord * libm::sin(mid));
            out = Self::new(x, y, self.heading + t);
        }
        out
    }

    /// Advance by `dt_s` at speed `speed_m_per_s` with path curvature changing
    /// linearly from `k0` to `k1` (1/m, = tan δ / L) over the step: heading by the
    /// trapezoidal rule, position along the chord of the batch's arc (see the type's
    /// doc). Does nothing at zero speed.
    #[inline]
    pub fn step(&mut self, dt_s: f64, speed_m_per_s: f64, k0: f64, k1: f64) {
        if speed_m_per_s == 0.0 {
            return;
        }
        let d = dt_s * speed_m_per_s;
        self.pending_dist += d;
        self.pending_turn += d * 0.5 * (k0 + k1);
        self.pending_steps += 1;
        if self.pending_steps >= BATCH_STEPS || libm::fabs(self.pending_turn) > BATCH_TURN {
            *self = self.settled();
        }
    }
}

/// Turning radius of the rear-axle centre, m, for path curvature tan δ / L; infinite
/// when straight. Signed: + = centre on the left.
pub fn turning_radius_m(wheelbase_m: f64, tan_delta: f64) -> f64 {
    if tan_delta == 0.0 {
        f64::INFINITY
    } else {
        wheelbase_m / tan_delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn constant_steer_drives_circle_of_radius_l_over_tan_delta() {
        let (l, delta, v, dt) = (1.82f64, 25f64.to_radians(), 2.0, 1e-4);
        let k = libm::tan(delta) / l;
        let r = turning_radius_m(l, libm::tan(delta));
        let mut s = VehicleState::default();
        // Centre of the circle for a start at the origin heading +X: (0, R).
        let n = (2.0 * PI * r / v / dt) as usize;
        let mut worst = 0.0f64;
        for _ in 0..n {
            s.step(dt, v, k, k);
            let d = libm::sqrt(s.x_m() * s.x_m() + (s.y_m() - r) * (s.y_m() - r));
            worst = worst.max((d - r).abs());
        }
        assert!(worst < 1e-9 * r, "radius error {worst}");
        // After one lap time the heading is 2π.
        assert!((s.heading_rad() - 2.0 * PI).abs() < 1e-3);
    }

    #[test]
    fn large_steps_use_exact_branch() {
        let (l, delta, v) = (1.82f64, 0.3f64, 3.0);
        let k = libm::tan(delta) / l;
        let r = l / libm::tan(delta);
        let mut s = VehicleState::default();
        for _ in 0..100 {
            s.step(0.01, v, k, k);
        }
        let d = libm::sqrt(s.x_m() * s.x_m() + (s.y_m() - r) * (s.y_m() - r));
        assert!((d - r).abs() < 1e-12 * r, "{d} vs {r}");
    }

    #[test]
    fn straight_when_no_steer() {
        let mut s = VehicleState::new(0.0, 0.0, 0.5);
        for _ in 0..1000 {
            s.step(1e-3, 1.0, 0.0, 0.0);
        }
        assert!((s.x_m() - libm::cos(0.5)).abs() < 1e-12);
        assert!((s.y_m() - libm::sin(0.5)).abs() < 1e-12);
        assert!(turning_radius_m(1.8, 0.0).is_infinite());
    }
}
