//! Carrying a reading of the shaft behind the tip to the tip, for one axis of the transverse
//! plane.
//!
//! A tracker that images the shaft `L` mm behind the tip (`sensing.behind_tip`) sees
//! r = p − m·L + u·κ·L²/2 on an arc of curvature κ bending along u (p: the tip, m: its slope
//! dp/dz), so r's slope is m − κ·u·L and r jumps when a roll turns u. A fit of r lags the tip's
//! slope by κ·L (a 3D law aims its rolls by that slope and overshoots), and each roll corrupts
//! the fit for a window. The ordered bending direction and a curvature κ̂ take both out before
//! the fit: r̃ = r − u·κ̂·L²/2 + G with dG/dz = κ̂·L·u is continuous and has the tip's slope, so
//! the fitted slope is m and the tip is r̃ − G + m·L.

use crate::sensing::Estimate;

/// One axis's lookback: what the controller side adds to a reading before the fit and takes
/// away from the fitted value after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftLookback {
    length: f64,
    curvature: f64,
    /// G: the slope the bending has added since the first reading, integrated over depth, mm.
    bent: f64,
    last_depth: Option<f64>,
}

impl ShaftLookback {
    /// A lookback of `length` mm along a shaft the controller side takes to bend with
    /// `curvature` (1/mm).
    pub fn new(length: f64, curvature: f64) -> Self {
        Self {
            length,
            curvature,
            bent: 0.0,
            last_depth: None,
        }
    }

    /// The reading to fit (r̃, mm) for a reading `value` of the shaft when the tip is at
    /// `depth` mm and the ordered bending direction has `bend` (its component on this axis)
    /// on this axis; `None` stays `None`.
    pub fn reading_to_fit(&mut self, value: Option<f64>, depth: f64, bend: f64) -> Option<f64> {
        let kl = self.curvature * self.length;
        if let Some(last) = self.last_depth {
            self.bent += kl * bend * (depth - last);
        }
        self.last_depth = Some(depth);
        value.map(|r| r - 0.5 * kl * self.length * bend + self.bent)
    }

    /// The estimate at the tip from a fit of the readings [`reading_to_fit`](Self::reading_to_fit) gave.
    pub fn at_tip(&self, fit: Estimate) -> Estimate {
        Estimate {
            y: fit.y - self.bent + fit.dy_dz * self.length,
            ..fit
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plant's reading of a shaft `l` behind a tip at depth z on arcs of curvature k
    /// bending along +1 before `z_roll` and −1 after it, starting straight at p = 0.
    fn planted(z: f64, k: f64, l: f64, z_roll: f64) -> (f64, f64, f64, f64) {
        let (p, m, u) = if z <= z_roll {
            (0.5 * k * z * z, k * z, 1.0)
        } else {
            let (p0, m0) = (0.5 * k * z_roll * z_roll, k * z_roll);
            let d = z - z_roll;
            (p0 + m0 * d - 0.5 * k * d * d, m0 - k * d, -1.0)
        };
        (p - m * l + 0.5 * u * k * l * l, p, m, u)
    }

    #[test]
    fn the_fitted_signal_has_the_tips_slope_through_a_roll_and_gives_the_tip_back() {
        let (k, l, z_roll) = (0.0035, 8.0, 60.0);
        let mut lb = ShaftLookback::new(l, k);
        let dz = 0.1;
        let mut prev: Option<(f64, f64)> = None;
        for i in 0..1200 {
            let z = i as f64 * dz;
            let (r, p, m, u) = planted(z, k, l, z_roll);
            let fit = lb.reading_to_fit(Some(r), z, u).expect("a reading");
            if let Some((z0, f0)) = prev {
                // r̃'s slope is the tip's (to the step's own error), also across the roll.
                let slope = (fit - f0) / (z - z0);
                assert!(
                    (slope - m).abs() < k * dz * 1.01 + 1e-12,
                    "z {z}: {slope} vs {m}"
                );
            }
            let tip = lb.at_tip(Estimate {
                y: fit,
                dy_dt: 0.0,
                dy_dz: m,
            });
            assert!((tip.y - p).abs() < 1e-9, "z {z}: {} vs {p}", tip.y);
            prev = Some((z, fit));
        }
    }

    #[test]
    fn no_length_changes_nothing() {
        let mut lb = ShaftLookback::new(0.0, 0.0035);
        assert_eq!(lb.reading_to_fit(Some(1.5), 10.0, 1.0), Some(1.5));
        assert_eq!(lb.reading_to_fit(Some(1.6), 12.0, -1.0), Some(1.6));
        assert_eq!(lb.reading_to_fit(None, 13.0, -1.0), None);
        let e = Estimate {
            y: 1.6,
            dy_dt: 0.2,
            dy_dz: 0.1,
        };
        assert_eq!(lb.at_tip(e), e);
    }
}
