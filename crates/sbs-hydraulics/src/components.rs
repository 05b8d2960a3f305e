//! Component equations: orifices, relief valve, flow control valve, spool lag.
//!
//! Each flow function returns the flow and its derivative with respect to the
//! pressure drop, so the fixed-step integrator can linearise it (a flow and its
//! slope cost one square root).

use crate::plant::fast::sqrt;

/// A flow through an element and its derivative with respect to the pressure drop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flow {
    /// Flow, m³/s, positive from the first node to the second.
    pub q: f64,
    /// ∂q/∂Δp, m³/(s·Pa), ≥ 0.
    pub g: f64,
}

/// Turbulent orifice q = Cq·A·√(2Δp/ρ) with a regularised root near Δp = 0.
///
/// `k = Cq·√(2/ρ)`. For |Δp| < p_t the root is replaced by
/// √p_t·(1.25·r − 0.25·r³), r = Δp/p_t, which has the same value and slope as
/// √Δp at r = ±1, is odd and strictly increasing (slope 1.25/√p_t at 0).
#[inline]
pub fn orifice(k: f64, area_m2: f64, dp_pa: f64, p_t: f64, sqrt_p_t: f64) -> Flow {
    if area_m2 == 0.0 {
        return Flow::default();
    }
    let c = k * area_m2;
    let a = dp_pa.abs();
    if a >= p_t {
        // √a and 1/a run in parallel (shorter dependency chain than c/√a), and
        // g = √a·(c/2a) waits for one multiplication after the root.
        let r = sqrt(a);
        let half_c_inv_a = 0.5 * c * (1.0 / a);
        let q = c * r;
        Flow {
            q: if dp_pa < 0.0 { -q } else { q },
            g: r * half_c_inv_a,
        }
    } else {
        // sqrt_p_t / p_t = 1 / sqrt_p_t.
        let inv_s = 1.0 / sqrt_p_t;
        let r = dp_pa * inv_s * inv_s;
        Flow {
            q: c * sqrt_p_t * (1.25 * r - 0.25 * r * r * r),
            g: c * inv_s * (1.25 - 0.75 * r * r),
        }
    }
}

/// Area of two turbulent orifices in series (same Cq and ρ): 1/A² = 1/A₁² + 1/A₂².
/// Exact for the square-root law.
#[inline]
pub fn series_area(a1: f64, a2: f64) -> f64 {
    if a1 <= 0.0 || a2 <= 0.0 {
        return 0.0;
    }
    a1 * a2 / sqrt(a1 * a1 + a2 * a2)
}

/// Opening area of one metering edge for normalised spool travel x
/// (positive = the direction that opens this edge); 0 inside the overlap.
#[inline]
pub fn edge_area(x: f64, overlap: f64, max_area: f64) -> f64 {
    ((x - overlap) / (1.0 - overlap)).clamp(0.0, 1.0) * max_area
}

/// Pressure relief valve, static characteristic: no flow below cracking, then a
/// linear rise to the rated flow at cracking + override (a direct-acting valve's
/// usual catalogue curve). Pressure is gauge, tank at 0.
#[inline]
pub fn relief(p_pa: f64, crack_pa: f64, conductance: f64) -> Flow {
    if p_pa > crack_pa {
        Flow {
            q: conductance * (p_pa - crack_pa),
            g: conductance,
        }
    } else {
        Flow::default()
    }
}

/// 2-way pressure-compensated flow control valve in series with the rest of a path.
///
/// `unregulated` is the flow the path would pass with the compensator fully open
/// (its metering orifice in series with the other orifices). The compensator
/// throttles so that the magnitude never exceeds `setting` (it then holds the flow,
/// independent of the pressure drop: slope 0). Reverse flow is limited the same way
/// (the valve is taken as symmetric; real ones have a reverse check, which changes
/// nothing for a steering circuit fed only from P).
#[inline]
pub fn flow_control(unregulated: Flow, setting: Option<f64>) -> Flow {
    match setting {
        Some(qs) if unregulated.q.abs() > qs => Flow {
            q: qs * unregulated.q.signum(),
            g: 0.0,
        },
        _ => unregulated,
    }
}

/// Smooth sign v/√(v² + ε²) and its derivative ε²/(v² + ε²)^{3/2}.
#[inline]
pub fn smooth_sign(v: f64, eps: f64) -> (f64, f64) {
    smooth_sign_eps_sq(v, eps * eps)
}

/// [`smooth_sign`] with ε² given (the plant keeps it precomputed).
#[inline]
pub fn smooth_sign_eps_sq(v: f64, eps_sq: f64) -> (f64, f64) {
    let d2 = v * v + eps_sq;
    // √d2 and 1/d2 run in parallel (a shorter dependency chain than 1/√d2: the
    // rod velocity's step-to-step chain runs through here).
    let r = sqrt(d2);
    let inv_d2 = 1.0 / d2;
    let inv_r = r * inv_d2;
    (v * inv_r, eps_sq * inv_d2 * inv_r)
}

/// Atmospheric pressure, Pa: gauge −1 bar is absolute vacuum.
const P_ATM: f64 = 1.0e5;
/// Bulk modulus floor as a fraction of β₀ (the vapour cavity's "stiffness").
const BETA_FLOOR: f64 = 1.0e-4;
/// Gauge pressure where the floor is reached.
const P_FLOOR: f64 = -P_ATM * (1.0 - BETA_FLOOR);

/// Effective bulk modulus with a simple cavitation law: β₀ above 0 bar gauge, falling
/// linearly to 1e-4·β₀ at −1 bar gauge (absolute vacuum) and staying there below.
///
/// A chamber that is sucked empty thus becomes very soft: the volume it "stores"
/// below vacuum stands for the vapour cavity, and its pressure stays within a few
/// hundred Pa of vacuum for cavities up to ~V/1000. Crude, but with
/// [`stored_per_volume`] / [`pressure_from_stored`] it keeps the oil volume ledger
/// exact and avoids impossible pressures when a load overruns the pump.
#[inline]
pub fn bulk_modulus(beta0: f64, p_pa: f64) -> f64 {
    if p_pa >= 0.0 {
        beta0
    } else {
        beta0 * ((p_pa + P_ATM) / P_ATM).max(BETA_FLOOR)
    }
}

/// Oil volume stored by compression per unit chamber volume, ∫₀ᵖ dp/β(p)
/// (dimensionless), for the law of [`bulk_modulus`].
#[inline]
pub fn stored_per_volume(beta0: f64, p_pa: f64) -> f64 {
    if p_pa >= 0.0 {
        p_pa / beta0
    } else if p_pa >= P_FLOOR {
        P_ATM / beta0 * libm::log((p_pa + P_ATM) / P_ATM)
    } else {
        P_ATM / beta0 * libm::log(BETA_FLOOR) + (p_pa - P_FLOOR) / (BETA_FLOOR * beta0)
    }
}

/// Inverse of [`stored_per_volume`].
#[inline]
pub fn pressure_from_stored(beta0: f64, w: f64) -> f64 {
    if w >= 0.0 {
        w * beta0
    } else {
        let w_floor = P_ATM / beta0 * libm::log(BETA_FLOOR);
        if w >= w_floor {
            P_ATM * (libm::exp(w * beta0 / P_ATM) - 1.0)
        } else {
            P_FLOOR + (w - w_floor) * BETA_FLOOR * beta0
        }
    }
}

/// New pressure after a linearised step Δp_lin taken with the capacitance at `p`:
/// the stored volume changes by Δp_lin/β(p) per unit volume, and the pressure is the
/// one that stores exactly that (equal to p + Δp_lin whenever both are ≥ 0).
#[inline]
pub fn pressure_after(beta0: f64, p: f64, dp_lin: f64) -> f64 {
    let p1 = p + dp_lin;
    if p >= 0.0 && p1 >= 0.0 {
        return p1;
    }
    let w = stored_per_volume(beta0, p) + dp_lin / bulk_modulus(beta0, p);
    pressure_from_stored(beta0, w)
}

/// Exact zero-order-hold discretisation of the spool lag ẍ = ω²(u − x) − 2ζωẋ.
///
/// With e = x − u, (e, ẋ) evolves as exp(A·h) with A = [[0, 1], [−ω², −2ζω]].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderLag {
    /// exp(A·h) row-major.
    pub phi: [[f64; 2]; 2],
}

impl SecondOrderLag {
    /// Transition matrix for natural frequency `w` (rad/s), damping `z`, step `h` (s).
    pub fn new(w: f64, z: f64, h: f64) -> Self {
        // exp(A h) = e^{σh} [ c0 I + c1 (A − σ I) ], σ = −ζω, (A − σI)² = (ζ²−1)ω² I.
        let sigma = -z * w;
        let d2 = (z * z - 1.0) * w * w;
        let (c0, c1) = if d2.abs() < 1e-12 * w * w {
            (1.0, h)
        } else if d2 > 0.0 {
            let d = libm::sqrt(d2);
            (libm::cosh(d * h), libm::sinh(d * h) / d)
        } else {
            let d = libm::sqrt(-d2);
            (libm::cos(d * h), libm::sin(d * h) / d)
        };
        let e = libm::exp(sigma * h);
        // A − σI = [[−σ, 1], [−ω², −2ζω − σ]] = [[ζω, 1], [−ω², −ζω]].
        let phi = [
            [e * (c0 + c1 * z * w), e * c1],
            [e * (-c1 * w * w), e * (c0 - c1 * z * w)],
        ];
        Self { phi }
    }

    /// Advance (x, ẋ) one step with the command u held constant. Once within 1e-9 of
    /// the command (and slower than 1e-6 /s) the spool is put exactly on it, so that
    /// the valve areas stop changing (they are cached while the spool is at rest).
    #[inline]
    pub fn step(&self, x: &mut f64, v: &mut f64, u: f64) {
        if *x == u && *v == 0.0 {
            return;
        }
        let e = *x - u;
        let e1 = self.phi[0][0] * e + self.phi[0][1] * *v;
        let v1 = self.phi[1][0] * e + self.phi[1][1] * *v;
        if libm::fabs(e1) < 1e-9 && libm::fabs(v1) < 1e-6 {
            *x = u;
            *v = 0.0;
        } else {
            *x = u + e1;
            *v = v1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orifice_matches_root_law_and_is_continuous() {
        let k = 0.67 * libm::sqrt(2.0 / 870.0);
        let pt = 1.0e4;
        let spt = libm::sqrt(pt);
        let f = orifice(k, 1e-5, 4.0e5, pt, spt);
        assert!((f.q - 0.67e-5 * libm::sqrt(2.0 * 4.0e5 / 870.0)).abs() < 1e-15);
        // Value and slope continuous at the joint.
        let a = orifice(k, 1e-5, pt * (1.0 - 1e-9), pt, spt);
        let b = orifice(k, 1e-5, pt * (1.0 + 1e-9), pt, spt);
        assert!((a.q - b.q).abs() < 1e-8 * b.q);
        assert!((a.g - b.g).abs() < 1e-6 * b.g);
        // Odd.
        let c = orifice(k, 1e-5, -2.0e3, pt, spt);
        let d = orifice(k, 1e-5, 2.0e3, pt, spt);
        assert_eq!(c.q, -d.q);
    }

    #[test]
    fn orifice_slope_is_derivative() {
        let k = 0.67 * libm::sqrt(2.0 / 870.0);
        let pt = 1.0e4;
        for dp in [-3.0e5f64, -5.0e3, 10.0, 7.0e3, 2.0e5] {
            let h = 1e-3 * (dp.abs() + 1.0);
            let fd =
                (orifice(k, 1e-5, dp + h, pt, 100.0).q - orifice(k, 1e-5, dp - h, pt, 100.0).q) / (2.0 * h);
            let g = orifice(k, 1e-5, dp, pt, 100.0).g;
            assert!((fd - g).abs() < 1e-5 * g, "dp {dp}: {fd} vs {g}");
        }
    }

    #[test]
    fn series_orifices_combine_exactly() {
        // Two orifices in series pass the same q; the total drop is the sum.
        let (a1, a2) = (3e-6, 5e-6);
        let q = 1e-4;
        let k = 0.67 * libm::sqrt(2.0 / 870.0);
        let dp = |a: f64| (q / (k * a)).powi(2);
        let total = dp(a1) + dp(a2);
        assert!((dp(series_area(a1, a2)) - total).abs() < 1e-9 * total);
    }

    #[test]
    fn stored_volume_law_is_inverse_and_matches_bulk_modulus() {
        let b = 1.0e9;
        for p in [-2.0e5, -0.99995e5, -0.9e5, -3.0e4, -1.0, 0.0, 5.0e6] {
            let w = stored_per_volume(b, p);
            assert!(
                (pressure_from_stored(b, w) - p).abs() < 1e-6 * (1.0 + p.abs()),
                "{p}"
            );
            // dw/dp = 1/β(p).
            let h = 1e-3;
            let fd = (stored_per_volume(b, p + h) - stored_per_volume(b, p - h)) / (2.0 * h);
            assert!((fd * bulk_modulus(b, p) - 1.0).abs() < 1e-4, "{p}: {fd}");
        }
        assert_eq!(pressure_after(b, 1.0e5, 2.0e5), 3.0e5);
    }

    #[test]
    fn critically_damped_lag_matches_closed_form() {
        let (w, h) = (150.0, 1e-4);
        let lag = SecondOrderLag::new(w, 1.0, h);
        let (mut x, mut v) = (0.0, 0.0);
        for _ in 0..200 {
            lag.step(&mut x, &mut v, 1.0);
        }
        let t = 200.0 * h;
        let exact = 1.0 - (1.0 + w * t) * libm::exp(-w * t);
        assert!((x - exact).abs() < 1e-12, "{x} vs {exact}");
    }

    #[test]
    fn underdamped_and_overdamped_lags_match_closed_form() {
        let (w, h, n) = (100.0, 2e-4, 150);
        let t = n as f64 * h;
        for z in [0.3, 2.0] {
            let lag = SecondOrderLag::new(w, z, h);
            let (mut x, mut v) = (0.0, 0.0);
            for _ in 0..n {
                lag.step(&mut x, &mut v, 1.0);
            }
            let exact = if z < 1.0 {
                let wd = w * libm::sqrt(1.0 - z * z);
                1.0 - libm::exp(-z * w * t) * (libm::cos(wd * t) + z * w / wd * libm::sin(wd * t))
            } else {
                let r = libm::sqrt(z * z - 1.0);
                let (s1, s2) = (-w * (z - r), -w * (z + r));
                1.0 - (s2 * libm::exp(s1 * t) - s1 * libm::exp(s2 * t)) / (s2 - s1)
            };
            assert!((x - exact).abs() < 1e-12, "z {z}: {x} vs {exact}");
        }
    }
}
