//! Kinematic single-track (bicycle) vehicle: rear axle reference point, no tyre slip.
//!
//! ẋ = V·cos ψ, ẏ = V·sin ψ, ψ̇ = V·tan δ / L, so a constant δ drives a circle of
//! radius L / tan δ about a centre on the rear axle line.

/// Vehicle pose on the ground plane (X east/forward at start, Y left).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    /// Rear-axle centre X, m.
    pub x_m: f64,
    /// Rear-axle centre Y, m.
    pub y_m: f64,
    /// Heading ψ, rad, + = counter-clockwise (left).
    pub heading_rad: f64,
    cos_h: f64,
    sin_h: f64,
}

impl Default for VehicleState {
    fn default() -> Self {
        Self::new(0.0, 0.0, 0.0)
    }
}

/// Rotate (c, s) by a small angle a with a 6th-order Taylor series (error < a⁷/5040,
/// i.e. round-off for the |a| ≲ 1e-3 rad of one step), avoiding sin/cos per step.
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

impl VehicleState {
    /// A pose.
    pub fn new(x_m: f64, y_m: f64, heading_rad: f64) -> Self {
        Self {
            x_m,
            y_m,
            heading_rad,
            cos_h: libm::cos(heading_rad),
            sin_h: libm::sin(heading_rad),
        }
    }

    /// Advance by `dt_s` at speed `speed_m_per_s` with path curvature changing
    /// linearly from `k0` to `k1` (1/m, = tan δ / L) over the step: heading by the
    /// trapezoidal rule, position along the chord of the arc (exact for constant
    /// curvature, 2nd order otherwise). Does nothing at zero speed.
    #[inline]
    pub fn step(&mut self, dt_s: f64, speed_m_per_s: f64, k0: f64, k1: f64) {
        if speed_m_per_s == 0.0 {
            return;
        }
        let dpsi = dt_s * speed_m_per_s * 0.5 * (k0 + k1);
        if libm::fabs(dpsi) > 1.0e-3 {
            // Large step (not the 1e-4 s plant step): exact trigonometry.
            let mid = self.heading_rad + 0.5 * dpsi;
            let chord = dt_s * speed_m_per_s * libm::sin(0.5 * dpsi) / (0.5 * dpsi);
            self.x_m += chord * libm::cos(mid);
            self.y_m += chord * libm::sin(mid);
            *self = Self::new(self.x_m, self.y_m, self.heading_rad + dpsi);
            return;
        }
        if dpsi == 0.0 {
            let d = dt_s * speed_m_per_s;
            self.x_m += d * self.cos_h;
            self.y_m += d * self.sin_h;
            return;
        }
        let (c0, s0) = (self.cos_h, self.sin_h);
        let (c1, s1) = rotate(c0, s0, dpsi);
        // The chord of the arc runs along (u0 + u1)/2, which has length cos(dψ/2); the
        // chord is V·dt·sinc(dψ/2) long, so the step is (u0 + u1)/2 · V·dt·tan(b)/b,
        // b = dψ/2 (exact for constant curvature).
        const T3: f64 = 1.0 / 3.0;
        const T5: f64 = 2.0 / 15.0;
        let b2 = 0.25 * dpsi * dpsi;
        let f = 0.5 * dt_s * speed_m_per_s * (1.0 + b2 * (T3 + b2 * T5));
        self.x_m += f * (c0 + c1);
        self.y_m += f * (s0 + s1);
        // Keep the unit vector on the circle (first-order Newton step; drift would be
        // O(n·ε) otherwise).
        let n = 1.5 - 0.5 * (c1 * c1 + s1 * s1);
        self.cos_h = c1 * n;
        self.sin_h = s1 * n;
        self.heading_rad += dpsi;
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
            let d = libm::sqrt(s.x_m * s.x_m + (s.y_m - r) * (s.y_m - r));
            worst = worst.max((d - r).abs());
        }
        assert!(worst < 1e-9 * r, "radius error {worst}");
        // After one lap time the heading is 2π.
        assert!((s.heading_rad - 2.0 * PI).abs() < 1e-3);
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
        let d = libm::sqrt(s.x_m * s.x_m + (s.y_m - r) * (s.y_m - r));
        assert!((d - r).abs() < 1e-12 * r, "{d} vs {r}");
    }

    #[test]
    fn straight_when_no_steer() {
        let mut s = VehicleState::new(0.0, 0.0, 0.5);
        for _ in 0..1000 {
            s.step(1e-3, 1.0, 0.0, 0.0);
        }
        assert!((s.x_m - libm::cos(0.5)).abs() < 1e-12);
        assert!((s.y_m - libm::sin(0.5)).abs() < 1e-12);
        assert!(turning_radius_m(1.8, 0.0).is_infinite());
    }
}
