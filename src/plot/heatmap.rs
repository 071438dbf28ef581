//! A filled-contour map of one quantity over a two-parameter grid (a design sweep over two craft
//! keys): each grid cell shaded by the level band its value falls in (ten equal bands between the
//! smallest and the largest value), a colour bar with the band edges, and cells without a value
//! (a failed point) hatched grey.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::Figure;

/// A map of `z` over the grid `x` × `y`.
#[derive(Debug, Clone)]
pub struct Heatmap {
    /// The title above the map.
    pub title: String,
    /// x-axis description (the first swept key, with its unit).
    pub x_desc: String,
    /// y-axis description (the second swept key).
    pub y_desc: String,
    /// What the colours show, with its unit.
    pub z_desc: String,
    /// Grid values along x (increasing).
    pub x: Vec<f64>,
    /// Grid values along y (increasing).
    pub y: Vec<f64>,
    /// z[i][j] at (x[i], y[j]); `None` where the point failed.
    pub z: Vec<Vec<Option<f64>>>,
    /// Text lines under the plot.
    pub card: Vec<String>,
}

/// Number of level bands.
const LEVELS: usize = 10;

/// The colour of band `b` of [`LEVELS`] (light yellow → dark blue, a sequential scale that
/// stays readable in grey).
fn band_color(b: usize) -> RGBColor {
    let t = b as f64 / (LEVELS - 1) as f64;
    let lerp = |a: f64, c: f64| (a + (c - a) * t).round() as u8;
    RGBColor(lerp(255.0, 8.0), lerp(247.0, 48.0), lerp(188.0, 107.0))
}

/// The cell edges of grid values `v`: midpoints, and half a step beyond each end.
fn edges(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    if n == 1 {
        return vec![v[0] - 0.5, v[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for w in v.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

/// A colour-bar label: four significant digits.
fn sig4(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{v:.3e}");
    }
    format!("{v:.*}", (3 - mag).max(0) as usize)
}

/// A tick label: four significant decimals at most, no "-0".
fn tick(v: f64) -> String {
    let t = format!("{v:.4}");
    let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
    if t == "-0" {
        "0".into()
    } else if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        t
    }
}

impl Figure for Heatmap {
    fn draw_on<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: &dyn std::fmt::Display| x.to_string();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let (w, h) = root.dim_in_pixel();
        let card_h = 18 * self.card.len() as u32 + 10;
        let (top, card) = root.split_vertically(h.saturating_sub(card_h));
        let (plot, bar) = top.split_horizontally(w.saturating_sub(150));
        let (xe, ye) = (edges(&self.x), edges(&self.y));
        let vals: Vec<f64> = self.z.iter().flatten().flatten().copied().collect();
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (
                lo - 0.5 * lo.abs().max(1e-12),
                lo + 0.5 * lo.abs().max(1e-12),
            )
        } else {
            (0.0, 1.0)
        };
        let band = |v: f64| (((v - lo) / (hi - lo) * LEVELS as f64) as usize).min(LEVELS - 1);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(82)
            .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .disable_mesh()
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|x| e(&x))?;
        for (i, row) in self.z.iter().enumerate() {
            for (j, z) in row.iter().enumerate() {
                let corners = [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])];
                let style = match z {
                    Some(v) => band_color(band(*v)).filled(),
                    None => RGBColor(200, 200, 200).filled(),
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(corners, style)))
                    .map_err(|x| e(&x))?;
            }
        }
        // colour bar: the band edges
        let (_, bh) = bar.dim_in_pixel();
        let top_px = 50i32;
        let step = ((bh as i32 - 110) / LEVELS as i32).max(8);
        bar.draw(&Text::new(
            self.z_desc.clone(),
            (6, 20),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
        for b in 0..LEVELS {
            let y = top_px + step * (LEVELS - 1 - b) as i32;
            bar.draw(&Rectangle::new(
                [(10, y), (34, y + step)],
                band_color(b).filled(),
            ))
            .map_err(|x| e(&x))?;
            let edge = lo + (hi - lo) * (b + 1) as f64 / LEVELS as f64;
            bar.draw(&Text::new(
                sig4(edge),
                (40, y - 6),
                ("sans-serif", 12).into_font().color(&BLACK),
            ))
            .map_err(|x| e(&x))?;
        }
        bar.draw(&Text::new(
            sig4(lo),
            (40, top_px + step * LEVELS as i32 - 6),
            ("sans-serif", 12).into_font().color(&BLACK),
        ))
        .map_err(|x| e(&x))?;
        if vals.len() < self.z.iter().map(Vec::len).sum::<usize>() {
            let y = top_px + step * LEVELS as i32 + 16;
            bar.draw(&Rectangle::new(
                [(10, y), (34, y + 14)],
                RGBColor(200, 200, 200).filled(),
            ))
            .map_err(|x| e(&x))?;
            bar.draw(&Text::new(
                "failed".to_string(),
                (40, y),
                ("sans-serif", 12).into_font().color(&BLACK),
            ))
            .map_err(|x| e(&x))?;
        }
        super::chart::draw_card(&card, &self.card)?;
        root.present().map_err(|x| e(&x))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels() {
        assert_eq!(sig4(4177.6918), "4178");
        assert_eq!(sig4(0.080734), "0.08073");
        assert_eq!(sig4(1.5e-4), "1.500e-4");
        assert_eq!(tick(-0.0), "0");
        assert_eq!(tick(0.30000000000000004), "0.3");
    }

    #[test]
    fn cell_edges_are_midpoints() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
    }

    #[test]
    fn colour_scale_is_monotone_in_lightness() {
        let l = |c: RGBColor| 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
        for b in 1..LEVELS {
            assert!(l(band_color(b)) < l(band_color(b - 1)));
        }
    }
}
