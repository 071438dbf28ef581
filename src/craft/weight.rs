//! The craft's weight against what carries it in calm water, a check of a craft file's
//! consistency (issue 35 item 6): the cushion's lift p0·L·B plus the sidehulls' buoyancy
//! ρ_w g n b d (x_fwd − x_aft), the rectangular wall-sided hulls of the sidehull strip model (MODEL.md §7). A file
//! whose mass, p0 and draft disagree by more than [`TOLERANCE`] describes no floating craft:
//! its heave stiffness and added mass come from a draft the craft would not have.

use super::Craft;

/// The largest |weight − support| / weight accepted without a warning.
pub const TOLERANCE: f64 = 0.10;

/// The forces of the balance [N] and the draft that would close it [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightBalance {
    /// m g [N].
    pub weight_n: f64,
    /// p0 L B [N].
    pub cushion_lift_n: f64,
    /// ρ_w g n b d (x_fwd − x_aft) [N].
    pub buoyancy_n: f64,
    /// The sidehull draft at which lift plus buoyancy equals the weight [m] (negative: the
    /// cushion alone lifts more than the weight).
    pub implied_draft_m: f64,
    /// The draft the craft file gives [m].
    pub draft_m: f64,
}

impl WeightBalance {
    /// The balance of `craft` as its file gives it.
    pub fn of(craft: &Craft) -> WeightBalance {
        let g = craft.environment.g;
        let c = &craft.cushion;
        let h = &craft.sidehulls;
        let waterplane = f64::from(h.count) * h.beam * (h.x_fwd - h.x_aft);
        let per_metre = craft.environment.rho_water * g * waterplane;
        let weight_n = craft.mass.mass * g;
        let cushion_lift_n = c.p0 * c.length * c.beam;
        WeightBalance {
            weight_n,
            cushion_lift_n,
            buoyancy_n: per_metre * h.draft,
            implied_draft_m: (weight_n - cushion_lift_n) / per_metre,
            draft_m: h.draft,
        }
    }

    /// (weight − lift − buoyancy) / weight.
    pub fn mismatch(&self) -> f64 {
        (self.weight_n - self.cushion_lift_n - self.buoyancy_n) / self.weight_n
    }

    /// A one-line warning when the mismatch is beyond [`TOLERANCE`], naming the forces and the
    /// draft that would balance them.
    pub fn warning(&self) -> Option<String> {
        let m = self.mismatch();
        (m.abs() > TOLERANCE).then(|| {
            format!(
                "weight {:.0} kN is {} than cushion lift {:.0} kN plus sidehull buoyancy {:.0} kN by {:.0} %: the draft that balances it is {:.2} m, the craft file gives {:.2} m (check mass, cushion.p0 and sidehulls.draft)",
                self.weight_n / 1e3,
                if m > 0.0 { "more" } else { "less" },
                self.cushion_lift_n / 1e3,
                self.buoyancy_n / 1e3,
                100.0 * m.abs(),
                self.implied_draft_m,
                self.draft_m
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn craft(name: &str) -> Craft {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("trials/crafts")
            .join(name);
        Craft::load(&path).unwrap()
    }

    #[test]
    fn the_reference_crafts_float_and_a_heavier_one_is_flagged() {
        // 140 t: 1373.4 kN; 4609.1 Pa × 28 m × 8 m = 1032.5 kN; 1025 × 9.81 × 2 × 0.5 × 35 m²
        // × 0.78 m = 274.5 kN: 4.8 % short, the draft 0.97 m the craft file's note gives
        let b = WeightBalance::of(&craft("ses35_bag.toml"));
        assert!((b.weight_n - 1_373_400.0).abs() < 1.0);
        assert!((b.cushion_lift_n - 1_032_444.1).abs() < 1.0);
        assert!((b.buoyancy_n - 274_508.3).abs() < 1.0, "{}", b.buoyancy_n);
        assert!((b.mismatch() - 0.0481).abs() < 1e-3, "{}", b.mismatch());
        assert!(
            (b.implied_draft_m - 0.969).abs() < 1e-3,
            "{}",
            b.implied_draft_m
        );
        assert_eq!(b.warning(), None);
        assert_eq!(
            WeightBalance::of(&craft("ses35_panel.toml")).warning(),
            None
        );
        let mut heavy = craft("ses35_bag.toml");
        heavy.mass.mass *= 1.3;
        let w = WeightBalance::of(&heavy).warning().unwrap();
        assert!(w.contains("more than cushion lift 1032 kN"), "{w}");
        assert!(w.contains("the craft file gives 0.78 m"), "{w}");
    }
}
