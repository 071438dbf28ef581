//! A fan's pressure–flow characteristic Q(p) for the time-domain model: a straight line through
//! (p0, Q0) with slope ∂Q/∂p, or a table of points interpolated by monotone piecewise-cubic
//! Hermite interpolation (PCHIP, Fritsch & Carlson 1980), so that the curve never overshoots
//! between points (no spurious extra rising part) and its slope is continuous.
//!
//! Written here rather than taken from a crate: the interpolation crates on the registry either
//! lack PCHIP or bring a numeric stack for thirty lines of arithmetic.

use super::Fan;

/// Q(p) of one fan [m³/s of p in Pa].
#[derive(Debug, Clone, PartialEq)]
pub struct FanCurve {
    /// Pressures of the points, strictly increasing [Pa].
    p: Vec<f64>,
    /// Flows at the points [m³/s].
    q: Vec<f64>,
    /// Slopes at the points [m³/(s Pa)].
    d: Vec<f64>,
}

impl FanCurve {
    /// The curve through `points` (p [Pa], Q [m³/s]); an error says why the points do not make
    /// a curve: fewer than two, not finite, or pressures not strictly increasing (then Q is not
    /// a function of p).
    pub fn from_points(points: &[[f64; 2]]) -> Result<FanCurve, String> {
        if points.len() < 2 {
            return Err(format!(
                "a fan curve needs at least two points [p_Pa, Q_m3s], got {}",
                points.len()
            ));
        }
        if let Some(i) = points
            .iter()
            .position(|pt| !(pt[0].is_finite() && pt[1].is_finite()))
        {
            return Err(format!("point {i} is not a pair of finite numbers"));
        }
        if let Some(i) = points.windows(2).position(|w| w[1][0] <= w[0][0]) {
            return Err(format!(
                "the pressures must increase strictly from point to point (point {} at {} Pa follows {} Pa): otherwise the flow is not a function of the pressure",
                i + 1,
                points[i + 1][0],
                points[i][0]
            ));
        }
        let p: Vec<f64> = points.iter().map(|pt| pt[0]).collect();
        let q: Vec<f64> = points.iter().map(|pt| pt[1]).collect();
        let d = pchip_slopes(&p, &q);
        Ok(FanCurve { p, q, d })
    }

    /// The straight line Q0 + ∂Q/∂p (p − p0).
    pub fn line(p0: f64, q0: f64, dq_dp: f64) -> FanCurve {
        FanCurve {
            p: vec![p0, p0 + 1.0],
            q: vec![q0, q0 + dq_dp],
            d: vec![dq_dp, dq_dp],
        }
    }

    /// The fan's curve: its table when given, the line through (p0, Q0) otherwise.
    pub fn of_fan(fan: &Fan, p0: f64) -> Result<FanCurve, String> {
        match &fan.curve {
            Some(points) => FanCurve::from_points(points),
            None => Ok(FanCurve::line(p0, fan.q0, fan.dq_dp)),
        }
    }

    /// The pressure range the points cover [Pa].
    pub fn range(&self) -> (f64, f64) {
        (self.p[0], self.p[self.p.len() - 1])
    }

    /// Q(p) [m³/s] and dQ/dp [m³/(s Pa)]; beyond the points the curve goes on along the end
    /// slope.
    pub fn eval(&self, p: f64) -> (f64, f64) {
        let n = self.p.len();
        // (a NaN pressure, from a state that blew up, falls into this branch and stays NaN)
        if p.is_nan() || p <= self.p[0] {
            return (self.q[0] + self.d[0] * (p - self.p[0]), self.d[0]);
        }
        if p >= self.p[n - 1] {
            return (
                self.q[n - 1] + self.d[n - 1] * (p - self.p[n - 1]),
                self.d[n - 1],
            );
        }
        // the interval [p_i, p_i+1] holding p
        let i = self.p.partition_point(|&x| x <= p) - 1;
        let h = self.p[i + 1] - self.p[i];
        let t = (p - self.p[i]) / h;
        let (q0, q1, d0, d1) = (self.q[i], self.q[i + 1], self.d[i] * h, self.d[i + 1] * h);
        let (t2, t3) = (t * t, t * t * t);
        let q = (2.0 * t3 - 3.0 * t2 + 1.0) * q0
            + (t3 - 2.0 * t2 + t) * d0
            + (-2.0 * t3 + 3.0 * t2) * q1
            + (t3 - t2) * d1;
        let dq = ((6.0 * t2 - 6.0 * t) * q0
            + (3.0 * t2 - 4.0 * t + 1.0) * d0
            + (-6.0 * t2 + 6.0 * t) * q1
            + (3.0 * t2 - 2.0 * t) * d1)
            / h;
        (q, dq)
    }
}

/// Fritsch–Carlson slopes: zero where the secant changes sign (a local extremum stays at the
/// point), a weighted harmonic mean of the neighbouring secants elsewhere, one-sided
/// shape-preserving formulas at the ends.
fn pchip_slopes(p: &[f64], q: &[f64]) -> Vec<f64> {
    let n = p.len();
    let h: Vec<f64> = p.windows(2).map(|w| w[1] - w[0]).collect();
    let del: Vec<f64> = q
        .windows(2)
        .zip(&h)
        .map(|(w, h)| (w[1] - w[0]) / h)
        .collect();
    if n == 2 {
        return vec![del[0], del[0]];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        if del[k - 1] * del[k] > 0.0 {
            let (w1, w2) = (2.0 * h[k] + h[k - 1], h[k] + 2.0 * h[k - 1]);
            d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 < 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    d[0] = end(h[0], h[1], del[0], del[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_the_points_and_keeps_their_shape() {
        // a fan with a stall hump: rising part 0–2000 Pa, falling beyond
        let pts = [
            [0.0, 120.0],
            [2000.0, 160.0],
            [4000.0, 155.0],
            [6000.0, 120.0],
        ];
        let c = FanCurve::from_points(&pts).unwrap();
        for pt in pts {
            assert!((c.eval(pt[0]).0 - pt[1]).abs() < 1e-12);
        }
        // monotone data stay monotone between points: no overshoot above the hump's top
        let mut prev = c.eval(2000.0).0;
        for i in 1..=200 {
            let (q, _) = c.eval(2000.0 + 20.0 * i as f64);
            assert!(q <= prev + 1e-12 && q <= 160.0, "{q}");
            prev = q;
        }
        // the slope is the derivative of the value (central difference)
        for p in [500.0, 2500.0, 4100.0, 5900.0] {
            let num = (c.eval(p + 1e-3).0 - c.eval(p - 1e-3).0) / 2e-3;
            assert!(
                (num - c.eval(p).1).abs() < 1e-6,
                "{p}: {num} vs {}",
                c.eval(p).1
            );
        }
        // linear data give the line exactly, inside and beyond the points
        let l = FanCurve::from_points(&[[0.0, 10.0], [1.0, 8.0], [3.0, 4.0]]).unwrap();
        for p in [-1.0, 0.5, 2.0, 5.0] {
            assert!((l.eval(p).0 - (10.0 - 2.0 * p)).abs() < 1e-12);
            assert!((l.eval(p).1 + 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn refuses_points_that_are_not_a_curve() {
        assert!(FanCurve::from_points(&[[1.0, 2.0]])
            .unwrap_err()
            .contains("at least two"));
        let e = FanCurve::from_points(&[[0.0, 1.0], [5.0, 2.0], [5.0, 3.0]]).unwrap_err();
        assert!(e.contains("not a function"), "{e}");
        assert!(FanCurve::from_points(&[[0.0, f64::NAN], [1.0, 2.0]]).is_err());
    }
}
