//! Steering linkage (paper Figs 1, 14): cylinder travel → tie rods → kingpin arms →
//! left and right wheel angles, and its inverse.
//!
//! Frame: X forward, Y left (ISO 8855), origin at the axle centre. Wheel angles are
//! positive to the left. Cylinder travel s is positive when the rod moves towards +Y,
//! which steers left (the arms and the cylinder are ahead of the axle).

use crate::params::{LinkageKind, LinkageParams};

/// Which wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wheel {
    /// Left front wheel (kingpin at +Y).
    Left,
    /// Right front wheel (kingpin at −Y).
    Right,
}

/// Wheel angle of one wheel in trigonometric form, plus the transmission ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelPose {
    /// cos δ.
    pub cos: f64,
    /// sin δ.
    pub sin: f64,
    /// dδ/ds, rad/m: kingpin rotation per metre of cylinder travel.
    pub ratio_rad_per_m: f64,
}

impl WheelPose {
    /// Wheel angle δ, rad, + = left.
    pub fn angle_rad(&self) -> f64 {
        libm::atan2(self.sin, self.cos)
    }
    /// tan δ.
    pub fn tan(&self) -> f64 {
        self.sin / self.cos
    }
}

/// Both wheels at one cylinder position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkagePose {
    /// Left wheel.
    pub left: WheelPose,
    /// Right wheel.
    pub right: WheelPose,
    tan_mean: f64,
}

impl LinkagePose {
    /// Both wheels, with the single-track angle computed from them.
    pub fn new(left: WheelPose, right: WheelPose) -> Self {
        let (tl, tr) = (left.tan(), right.tan());
        let s = tl + tr;
        let tan_mean = if s == 0.0 { 0.0 } else { 2.0 * tl * tr / s };
        Self {
            left,
            right,
            tan_mean,
        }
    }

    /// tan of the single-track (bicycle) steering angle: cot δ = (cot δ_L + cot δ_R)/2,
    /// the angle that gives the same path curvature at the axle centre.
    #[inline]
    pub fn tan_mean(&self) -> f64 {
        self.tan_mean
    }
    /// Single-track steering angle, rad.
    pub fn mean_angle_rad(&self) -> f64 {
        libm::atan(self.tan_mean())
    }
}

/// Precomputed linkage geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linkage {
    kind: LinkageKind,
    r: f64,
    inv_r: f64,
    half_spacing: f64,
    cos_b: f64,
    sin_b: f64,
    x_cyl: f64,
    y_end: f64,
    tie: f64,
}

impl Linkage {
    /// Build from parameters (assumed validated).
    pub fn new(p: &LinkageParams) -> Self {
        let (sin_b, cos_b) = (
            libm::sin(p.ackermann_arm_angle_rad),
            libm::cos(p.ackermann_arm_angle_rad),
        );
        let r = p.kingpin_arm_m;
        let half_spacing = 0.5 * p.kingpin_spacing_m;
        Self {
            kind: p.kind,
            r,
            inv_r: 1.0 / r,
            half_spacing,
            cos_b,
            sin_b,
            // Cylinder axis through the arm ends at centre: the tie rods are then
            // parallel to the axle at straight ahead.
            x_cyl: r * cos_b,
            y_end: p.rod_end_half_span_m,
            tie: half_spacing + r * sin_b - p.rod_end_half_span_m,
        }
    }

    /// Tie-rod length, m (trapezoid).
    pub fn tie_rod_m(&self) -> f64 {
        self.tie
    }

    /// Wheel angles and ratios at cylinder travel `s_m`.
    #[inline(always)]
    pub fn pose(&self, s_m: f64) -> LinkagePose {
        match self.kind {
            LinkageKind::Parallel => {
                let sin = (s_m * self.inv_r).clamp(-1.0, 1.0);
                let c2 = 1.0 - sin * sin;
                let cos = crate::plant::fast::sqrt(c2);
                // 1/cos = cos/cos², the reciprocal in parallel with the root (the
                // rod position's step-to-step chain runs through here).
                // ratio = (1/r)/cos, tan = sin/cos: the factors beside the root are
                // formed while it runs.
                let (ratio_rad_per_m, tan_mean) = if c2 > 0.0 {
                    let ic2 = 1.0 / c2;
                    (cos * (self.inv_r * ic2), cos * (sin * ic2))
                } else {
                    (f64::INFINITY, sin * f64::INFINITY)
                };
                let w = WheelPose {
                    cos,
                    sin,
                    ratio_rad_per_m,
                };
                // Both wheels alike: the single-track angle is the wheel angle.
                LinkagePose {
                    left: w,
                    right: w,
                    tan_mean,
                }
            }
            LinkageKind::Trapezoid => LinkagePose::new(
                self.trapezoid_wheel(Wheel::Left, s_m),
                self.trapezoid_wheel(Wheel::Right, s_m),
            ),
        }
    }

    /// Kingpin position, arm direction at δ = 0, rod end, and the intersection sign.
    #[inline]
    fn frame(&self, w: Wheel) -> (f64, f64, f64, f64) {
        // (kingpin y, sin φ0, rod-end y offset, side sign)
        match w {
            Wheel::Left => (self.half_spacing, self.sin_b, self.y_end, 1.0),
            Wheel::Right => (-self.half_spacing, -self.sin_b, -self.y_end, -1.0),
        }
    }

    /// Arm-end point on the kingpin circle that is one tie rod from the rod end
    /// (circle–circle intersection, the branch ahead of the axle).
    #[inline]
    fn trapezoid_wheel(&self, w: Wheel, s: f64) -> WheelPose {
        let (ky, sin0, yoff, side) = self.frame(w);
        let (rx, ry) = (self.x_cyl, yoff + s);
        let (dx, dy) = (rx, ry - ky);
        let d2 = dx * dx + dy * dy;
        let d = crate::plant::fast::sqrt(d2);
        let a = (self.r * self.r - self.tie * self.tie + d2) / (2.0 * d);
        let h = crate::plant::fast::sqrt((self.r * self.r - a * a).max(0.0));
        let (ex, ey) = (dx / d, dy / d);
        let px = a * ex - side * h * ey;
        let py = a * ey + side * h * ex;
        // Arm unit vector (relative to the kingpin).
        let (ax, ay) = (px / self.r, py / self.r);
        let cos0 = self.cos_b;
        let cos = ax * cos0 + ay * sin0;
        let sin = ay * cos0 - ax * sin0;
        // dδ/ds = (P−R)_y / ((P−R)·P'), P' = r(−a_y, a_x).
        let (qx, qy) = (px - dx, py - dy);
        let ratio = qy / (self.r * (-qx * ay + qy * ax));
        WheelPose {
            cos,
            sin,
            ratio_rad_per_m: ratio,
        }
    }

    /// Cylinder travel that puts wheel `w` at angle `delta_rad` (inverse of [`Self::pose`]).
    pub fn position_for_angle(&self, w: Wheel, delta_rad: f64) -> f64 {
        match self.kind {
            LinkageKind::Parallel => self.r * libm::sin(delta_rad),
            LinkageKind::Trapezoid => {
                let (ky, sin0, yoff, _) = self.frame(w);
                let cos0 = self.cos_b;
                let (c, s) = (libm::cos(delta_rad), libm::sin(delta_rad));
                // Arm direction φ0 + δ.
                let ax = cos0 * c - sin0 * s;
                let ay = sin0 * c + cos0 * s;
                let (px, py) = (self.r * ax, ky + self.r * ay);
                let dx = px - self.x_cyl;
                let run = libm::sqrt((self.tie * self.tie - dx * dx).max(0.0));
                // The rod end is inboard of the arm end.
                let ry = match w {
                    Wheel::Left => py - run,
                    Wheel::Right => py + run,
                };
                ry - yoff
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn trapezoid() -> Linkage {
        Linkage::new(&LinkageParams {
            kind: LinkageKind::Trapezoid,
            ..LinkageParams::default()
        })
    }

    #[test]
    fn parallel_angle_and_back_is_identity() {
        let l = Linkage::new(&LinkageParams::default());
        for i in -20..=20 {
            let s = 0.0065 * i as f64;
            let p = l.pose(s);
            let back = l.position_for_angle(Wheel::Left, p.left.angle_rad());
            assert!((back - s).abs() < 1e-15, "{s} -> {back}");
            assert_eq!(p.left, p.right);
        }
        // 60° needs r_K·sin 60° (DESIGN.md §4 anchor 0.134 m).
        let s60 = l.position_for_angle(Wheel::Left, PI / 3.0);
        assert!((s60 - 0.134_234).abs() < 1e-6);
    }

    #[test]
    fn trapezoid_angle_and_back_is_identity() {
        let l = trapezoid();
        // The default 36° splay reaches toggle (arm along the tie rod) at ≈ 0.064 m.
        for i in -20..=20 {
            let s = 0.0027 * i as f64;
            let p = l.pose(s);
            for (w, wp) in [(Wheel::Left, p.left), (Wheel::Right, p.right)] {
                let back = l.position_for_angle(w, wp.angle_rad());
                assert!((back - s).abs() < 1e-12, "{w:?} {s} -> {back}");
            }
        }
    }

    #[test]
    fn trapezoid_angles_satisfy_the_linkage_constraints() {
        // Independent check: bisection on |P(δ) − R(s)| = tie rod for the left wheel.
        let p = LinkageParams {
            kind: LinkageKind::Trapezoid,
            ..LinkageParams::default()
        };
        let l = Linkage::new(&p);
        let r = p.kingpin_arm_m;
        let b = p.ackermann_arm_angle_rad;
        let ky = 0.5 * p.kingpin_spacing_m;
        let xc = r * libm::cos(b);
        for s in [-0.054, -0.03, 0.0, 0.02, 0.054] {
            let f = |d: f64| {
                let px = r * libm::cos(b + d);
                let py = ky + r * libm::sin(b + d);
                let (ex, ey) = (px - xc, py - (p.rod_end_half_span_m + s));
                libm::sqrt(ex * ex + ey * ey) - l.tie_rod_m()
            };
            let (mut lo, mut hi) = (-1.3, 1.3);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if f(lo) * f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let got = l.pose(s).left.angle_rad();
            assert!((got - 0.5 * (lo + hi)).abs() < 1e-10, "s {s}: {got} vs {lo}");
        }
    }

    #[test]
    fn trapezoid_inner_wheel_turns_more_and_is_near_ackermann() {
        let p = LinkageParams {
            kind: LinkageKind::Trapezoid,
            ..LinkageParams::default()
        };
        let l = Linkage::new(&p);
        let wheelbase = 1.82;
        // Left turn: left wheel is inner. Ideal Ackermann: cot δo − cot δi = k/L.
        for inner_deg in [10.0f64, 20.0, 30.0, 40.0] {
            let s = l.position_for_angle(Wheel::Left, inner_deg.to_radians());
            let pose = l.pose(s);
            let (inner, outer) = (pose.left.angle_rad(), pose.right.angle_rad());
            assert!(inner > outer && outer > 0.0);
            let ideal_outer = libm::atan(1.0 / (1.0 / libm::tan(inner) + p.kingpin_spacing_m / wheelbase));
            assert!(
                (outer - ideal_outer).abs() < 0.4f64.to_radians(),
                "inner {inner_deg}: outer {} ideal {}",
                outer.to_degrees(),
                ideal_outer.to_degrees()
            );
        }
        let s = l.position_for_angle(Wheel::Left, 15f64.to_radians());
        let pose = l.pose(s);
        let (inner, outer) = (pose.left.angle_rad(), pose.right.angle_rad());
        // Mirror symmetry: a right turn gives the mirrored angles.
        let pr = l.pose(-s);
        assert!((pr.right.angle_rad() + inner).abs() < 1e-12);
        assert!((pr.left.angle_rad() + outer).abs() < 1e-12);
    }

    #[test]
    fn ratio_is_derivative_of_angle() {
        for (l, smax) in [
            (Linkage::new(&LinkageParams::default()), 0.125),
            (trapezoid(), 0.054),
        ] {
            for s in [-smax, -0.4 * smax, 0.0, 0.56 * smax, smax] {
                let h = 1e-6;
                let (a, b) = (l.pose(s + h), l.pose(s - h));
                let fd_l = (a.left.angle_rad() - b.left.angle_rad()) / (2.0 * h);
                let fd_r = (a.right.angle_rad() - b.right.angle_rad()) / (2.0 * h);
                let p = l.pose(s);
                assert!((fd_l - p.left.ratio_rad_per_m).abs() < 1e-6 * fd_l.abs());
                assert!((fd_r - p.right.ratio_rad_per_m).abs() < 1e-6 * fd_r.abs());
            }
        }
    }

    #[test]
    fn centre_is_straight_ahead() {
        let p = trapezoid().pose(0.0);
        assert!(p.left.angle_rad().abs() < 1e-15 && p.right.angle_rad().abs() < 1e-15);
        assert_eq!(p.tan_mean(), 0.0);
    }
}
