//! A tracker that sees the shaft behind the tip: a transverse image plane trailing the tip by
//! d (along the shaft) shows the needle where the tip was d earlier. On the current arc (signed
//! in-plane curvature k, tip angle θ) going back an arc length d gives, exactly,
//!
//! ```text
//! y(−d) = y − (cos(θ − k·d) − cos θ) / k        (y − d·sin θ for k = 0)
//! ```
//!
//! A flip within the last d mm changed the arc; the error of using the current arc there is
//! second order in d (a few µm for d ≤ 10 mm and k = 0.003 1/mm).

/// The deflection at arc length `back` (mm) behind a tip at deflection `y` (mm) with angle
/// `theta` (rad) on an arc of signed curvature `k` (1/mm).
pub fn deflection_behind(y: f64, theta: f64, k: f64, back: f64) -> f64 {
    if k.abs() * back < 1e-9 {
        return y - back * theta.sin();
    }
    y - ((theta - k * back).cos() - theta.cos()) / k
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::PlanarTip;

    #[test]
    fn going_back_along_the_arc_returns_to_where_the_tip_was() {
        for &(k, theta) in &[(0.003, 0.02), (-0.003, -0.01), (0.0, 0.015), (0.01, -0.2)] {
            let mut tip = PlanarTip::new(0.0, 0.3, theta);
            let before = tip.y;
            tip.advance(k, 8.0);
            let back = deflection_behind(tip.y, tip.theta(), k, 8.0);
            assert!((back - before).abs() < 1e-12, "k {k}: {back} vs {before}");
        }
    }
}
