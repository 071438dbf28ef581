//! The stabilisation diagram: the poles of increasing model order, a pole called stable when
//! the previous order has one of nearly the same frequency, damping and shape, and the stable
//! poles gathered into clusters, one per physical mode. Noise and the colouring of the
//! excitation give poles that move with the order; a structural mode does not.

use num_complex::Complex64;

use super::ssi::{mac, Pole};

/// When a pole counts as stable, and when a cluster of stable poles counts as a mode.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Criteria {
    /// Largest relative change of frequency from the previous order [-].
    pub df_rel: f64,
    /// Largest relative change of damping ratio [-].
    pub dzeta_rel: f64,
    /// Smallest MAC with the previous order's pole [-].
    pub mac_min: f64,
    /// A mode needs stable poles at this share of the orders compared [-].
    pub min_share: f64,
    /// Poles with a damping ratio outside (0, this) are dropped as non-physical [-].
    pub zeta_max: f64,
}

impl Default for Criteria {
    /// 2 % in frequency, 10 % in damping, MAC 0.9, stable at 30 % of the orders, ζ < 0.6 (the
    /// heave/uniform-pressure mode of an SES has ζ ≈ 0.25–0.3). The common 1 %/5 %/0.95 finds
    /// the heavily damped modes of a two-minute sea-trial record in only a few of its
    /// delete-one replicates.
    fn default() -> Criteria {
        Criteria {
            df_rel: 0.02,
            dzeta_rel: 0.1,
            mac_min: 0.9,
            min_share: 0.3,
            zeta_max: 0.6,
        }
    }
}

/// A pole of the diagram with its order and whether it is stable.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DiagramPole {
    /// Model order.
    pub order: usize,
    /// Undamped natural frequency [Hz].
    pub f_n_hz: f64,
    /// Damping ratio [-].
    pub zeta: f64,
    /// Stable against the previous order.
    pub stable: bool,
}

/// A cluster of stable poles: one mode.
#[derive(Debug, Clone)]
pub struct Cluster {
    /// Median natural frequency of the members [Hz].
    pub f_n_hz: f64,
    /// Median damping ratio [-].
    pub zeta: f64,
    /// The shape of the member nearest the median frequency.
    pub shape: Vec<Complex64>,
    /// Number of stable poles in it.
    pub members: usize,
}

/// Whether `p` has a match in `previous` within the criteria.
fn is_stable(p: &Pole, previous: &[Pole], c: &Criteria) -> bool {
    previous.iter().any(|q| {
        (q.f_n_hz - p.f_n_hz).abs() <= c.df_rel * p.f_n_hz
            && (q.zeta - p.zeta).abs() <= c.dzeta_rel * p.zeta
            && mac(&p.shape, &q.shape) >= c.mac_min
    })
}

/// The diagram of `by_order` (poles per increasing order, already restricted to the band and
/// to physical damping) and the clusters of its stable poles that reach the criteria's share of
/// the orders, by increasing frequency.
pub fn stabilise(
    by_order: &[(usize, Vec<Pole>)],
    c: &Criteria,
) -> (Vec<DiagramPole>, Vec<Cluster>) {
    let mut diagram = Vec::new();
    let mut stable: Vec<&Pole> = Vec::new();
    for (k, (order, poles)) in by_order.iter().enumerate() {
        for p in poles {
            let s = k > 0 && is_stable(p, &by_order[k - 1].1, c);
            diagram.push(DiagramPole {
                order: *order,
                f_n_hz: p.f_n_hz,
                zeta: p.zeta,
                stable: s,
            });
            if s {
                stable.push(p);
            }
        }
    }
    stable.sort_by(|a, b| a.f_n_hz.total_cmp(&b.f_n_hz));
    let mut groups: Vec<Vec<&Pole>> = Vec::new();
    for p in stable {
        let home = groups.iter_mut().find(|g| {
            let f = median(g.iter().map(|q| q.f_n_hz).collect());
            (p.f_n_hz - f).abs() <= 2.0 * c.df_rel * f && mac(&p.shape, &g[0].shape) >= 0.8
        });
        match home {
            Some(g) => g.push(p),
            None => groups.push(vec![p]),
        }
    }
    let compared = by_order.len().saturating_sub(1).max(1) as f64;
    let need = (c.min_share * compared).ceil().max(2.0) as usize;
    let mut clusters: Vec<Cluster> = groups
        .into_iter()
        .filter(|g| g.len() >= need)
        .map(|g| {
            let f = median(g.iter().map(|q| q.f_n_hz).collect());
            let z = median(g.iter().map(|q| q.zeta).collect());
            let near = g
                .iter()
                .min_by(|a, b| (a.f_n_hz - f).abs().total_cmp(&(b.f_n_hz - f).abs()))
                .expect("non-empty group");
            Cluster {
                f_n_hz: f,
                zeta: z,
                shape: near.shape.clone(),
                members: g.len(),
            }
        })
        .collect();
    clusters.sort_by(|a, b| a.f_n_hz.total_cmp(&b.f_n_hz));
    (diagram, clusters)
}

/// The median of `v` (NaN for an empty list).
fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pole(f: f64, z: f64, s: &[f64]) -> Pole {
        Pole {
            f_n_hz: f,
            zeta: z,
            shape: s.iter().map(|&v| Complex64::new(v, 0.0)).collect(),
        }
    }

    #[test]
    fn a_pole_that_stays_is_a_mode_and_one_that_wanders_is_not() {
        let orders: Vec<(usize, Vec<Pole>)> = (0..6)
            .map(|k| {
                let wander = 3.0 + 0.3 * k as f64;
                (
                    2 * k + 2,
                    vec![
                        pole(5.0 + 0.001 * k as f64, 0.1, &[1.0, -1.0]),
                        pole(wander, 0.05, &[1.0, 0.5]),
                    ],
                )
            })
            .collect();
        let (diagram, clusters) = stabilise(&orders, &Criteria::default());
        assert_eq!(diagram.len(), 12);
        assert_eq!(diagram.iter().filter(|d| d.stable).count(), 5);
        assert_eq!(clusters.len(), 1);
        assert!((clusters[0].f_n_hz - 5.003).abs() < 1e-9);
        assert_eq!(clusters[0].members, 5);
    }
}
