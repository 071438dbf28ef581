//! The Chapter 2 figure catalogue (Steen 1993, figures 2.3–2.28): what each figure shows, from
//! which trial, and what the thesis says about it as checkable claims.

/// What a figure plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind<'a> {
    /// The auto-spectrum of one channel.
    Psd(&'a str),
    /// |S_xy| and the unwrapped phase of S_xy on twin axes.
    Cross(&'a str, &'a str),
    /// Coherence γ²_xy with the 95 % significance level.
    Coherence(&'a str, &'a str),
    /// The auto-spectra of two channels and the phase of their cross-spectrum.
    PsdPairPhase(&'a str, &'a str),
}

/// A statement of the thesis about a figure, checked on the computed spectra.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Claim {
    /// The plotted magnitude (auto-spectrum of `.0`, or |S| of a cross figure with `"cross"`)
    /// has a peak in [lo, hi]: a local maximum there at least 1.5 × the lowest value between it
    /// and each of lo − 1 and hi + 1 Hz.
    PeakIn(&'static str, f64, f64),
    /// The magnitude's largest value over 0.5–10 Hz lies in [lo, hi] (one dominating peak).
    DominantIn(&'static str, f64, f64),
    /// The phase of Σ S_xy over [lo, hi] is `deg` ± `tol` (mod 360).
    Phase(f64, f64, f64, f64),
    /// The coherence's maximum over [lo, hi] exceeds `min`.
    CoherentIn(f64, f64, f64),
    /// The mean coherence over [lo, hi] exceeds `min`.
    MeanCoherence(f64, f64, f64),
    /// The band std of channel `.0` over [lo, hi] is below `ratio` × that of channel `.1`.
    WeakerThan(&'static str, &'static str, f64, f64, f64),
}

/// One figure of the catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Identifier, e.g. `fig2_10`.
    pub id: &'static str,
    /// The thesis's figure number.
    pub thesis: &'static str,
    /// What the figure shows, in cobble's words.
    pub caption: &'static str,
    /// Manifest entry of the trial.
    pub trial: &'static str,
    /// What is plotted.
    pub kind: Kind<'static>,
    /// Upper end of the frequency axis [Hz].
    pub x_max: f64,
    /// What the thesis says, in cobble's words.
    pub thesis_says: &'static str,
    /// The statements checked on the data: (claim, whether the synthetic stand-in reproduces it).
    pub claims: Vec<(Claim, bool)>,
}

/// The Chapter 2 figures.
pub fn chapter2() -> Vec<Entry> {
    use Claim::*;
    use Kind::*;
    let bag = "bag_45kn";
    let bag0 = "bag_0kn_calm";
    let panel = "panel_45kn";
    let panel0 = "panel_0kn_calm";
    let two_and_five =
        |ch: &'static str| vec![(PeakIn(ch, 1.6, 2.4), true), (PeakIn(ch, 4.4, 5.6), true)];
    let mut v = vec![
        Entry { id: "fig2_3", thesis: "2.3", caption: "Vertical acceleration at the bow, bag craft, 45 kn, head seas (Hs 0.3–0.4 m)", trial: bag, kind: Psd("acc_bow"), x_max: 10.0, thesis_says: "energy concentrated around 2 Hz and 5 Hz", claims: two_and_five("acc_bow") },
        Entry { id: "fig2_4", thesis: "2.4", caption: "Vertical acceleration near the centre of gravity, bag craft, 45 kn", trial: bag, kind: Psd("acc_cg"), x_max: 10.0, thesis_says: "energy around 2 Hz and 5 Hz; at 2 Hz about as large as at bow and stern (heave)", claims: vec![(PeakIn("acc_cg", 1.6, 2.4), true)] },
        Entry { id: "fig2_5", thesis: "2.5", caption: "Vertical acceleration at the stern, bag craft, 45 kn", trial: bag, kind: Psd("acc_stern"), x_max: 10.0, thesis_says: "energy around 2 Hz and 5 Hz", claims: two_and_five("acc_stern") },
        Entry { id: "fig2_6", thesis: "2.6", caption: "Cushion pressure at the bow, bag craft, 45 kn", trial: bag, kind: Psd("p_fwd"), x_max: 10.0, thesis_says: "energy around 2 Hz and 5 Hz", claims: two_and_five("p_fwd") },
        Entry { id: "fig2_7", thesis: "2.7", caption: "Cushion pressure at the cushion centre, bag craft, 45 kn", trial: bag, kind: Psd("p_mid"), x_max: 10.0, thesis_says: "energy only around 2 Hz: the 5 Hz peak is at the ends, not in the middle", claims: vec![(PeakIn("p_mid", 1.6, 2.4), true), (WeakerThan("p_mid", "p_aft", 4.5, 5.5, 0.4), true)] },
        Entry { id: "fig2_8", thesis: "2.8", caption: "Cushion pressure at the stern, bag craft, 45 kn", trial: bag, kind: Psd("p_aft"), x_max: 10.0, thesis_says: "energy around 2 Hz and 5 Hz", claims: two_and_five("p_aft") },
        Entry { id: "fig2_9", thesis: "2.9", caption: "Air pressure in the bag, bag craft, 45 kn", trial: bag, kind: Psd("p_bag"), x_max: 10.0, thesis_says: "same shape as the aft pressure, std about 1.3 × that of the aft pressure", claims: two_and_five("p_bag") },
        Entry { id: "fig2_10", thesis: "2.10", caption: "Cross spectrum of the cushion pressure at the stern and at the bow, bag craft, 45 kn", trial: bag, kind: Cross("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "peaks at 2 and 5 Hz; phase about 0° up to 3 Hz, about 180° from 4 to above 8 Hz, about 360° beyond 9 Hz", claims: vec![(PeakIn("cross", 1.6, 2.4), true), (PeakIn("cross", 4.4, 5.6), true), (Phase(1.0, 3.0, 0.0, 30.0), true), (Phase(4.0, 8.0, 180.0, 35.0), true), (Phase(9.5, 10.5, 360.0, 45.0), true)] },
        Entry { id: "fig2_11", thesis: "2.11", caption: "Coherence of the cushion pressure at the stern and at the bow, bag craft, 45 kn", trial: bag, kind: Coherence("p_aft", "p_fwd"), x_max: 12.0, thesis_says: "almost one around 2 Hz and 5 Hz; large also at 10 Hz", claims: vec![(CoherentIn(1.6, 2.4, 0.9), true), (CoherentIn(4.5, 5.5, 0.9), true), (CoherentIn(9.5, 10.5, 0.8), true)] },
        Entry { id: "fig2_12", thesis: "2.12", caption: "Cross spectrum of the cushion pressure at the stern and the bag pressure, bag craft, 45 kn", trial: bag, kind: Cross("p_aft", "p_bag"), x_max: 12.0, thesis_says: "peaks at 2 and 5 Hz; basically in phase up to 7 Hz, and again around 10 Hz", claims: vec![(PeakIn("cross", 1.6, 2.4), true), (Phase(1.0, 7.0, 0.0, 20.0), true), (Phase(9.5, 10.5, 0.0, 30.0), true)] },
        Entry { id: "fig2_13", thesis: "2.13", caption: "Coherence of the cushion pressure at the stern and the bag pressure, bag craft, 45 kn", trial: bag, kind: Coherence("p_aft", "p_bag"), x_max: 12.0, thesis_says: "almost one up to 7 Hz, a drop from 7 to 9 Hz, almost one again from 9 to 12 Hz", claims: vec![(MeanCoherence(1.0, 7.0, 0.9), true), (CoherentIn(9.0, 12.0, 0.9), true)] },
        Entry { id: "fig2_14", thesis: "2.14", caption: "Cross spectrum of the cushion pressure at the stern and at the bow, bag craft, zero speed, calm water", trial: bag0, kind: Cross("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "peaks at 2 and 5 Hz as at 45 kn; phase 0° up to 3 Hz, 180° from 4 to above 8 Hz", claims: vec![(PeakIn("cross", 1.4, 2.4), true), (PeakIn("cross", 4.4, 5.6), true), (Phase(1.0, 2.5, 0.0, 35.0), true), (Phase(4.5, 8.0, 180.0, 35.0), true)] },
        Entry { id: "fig2_15", thesis: "2.15", caption: "Coherence of the cushion pressure at the stern and at the bow, bag craft, zero speed", trial: bag0, kind: Coherence("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "nearly one around 2 Hz and around 5 Hz", claims: vec![(CoherentIn(1.4, 2.4, 0.9), true), (CoherentIn(4.5, 5.5, 0.85), true)] },
        Entry { id: "fig2_16", thesis: "2.16", caption: "Cross spectrum of the cushion pressure at the stern and the bag pressure, bag craft, zero speed", trial: bag0, kind: Cross("p_aft", "p_bag"), x_max: 10.0, thesis_says: "about 30° out of phase from 4 to 6 Hz and around 10 Hz", claims: vec![(Phase(4.0, 6.0, 30.0, 15.0), false)] },
        Entry { id: "fig2_17", thesis: "2.17", caption: "Coherence of the cushion pressure at the stern and the bag pressure, bag craft, zero speed", trial: bag0, kind: Coherence("p_aft", "p_bag"), x_max: 10.0, thesis_says: "almost one around 2 Hz and 5 Hz, some coherence at 10 Hz", claims: vec![(CoherentIn(1.4, 2.4, 0.9), true), (CoherentIn(4.5, 5.5, 0.9), true)] },
    ];
    let six = |ch: &'static str| vec![(PeakIn(ch, 5.4, 6.8), true)];
    v.extend([
        Entry { id: "fig2_18", thesis: "2.18", caption: "Vertical acceleration at the bow, panel craft, 45 kn, head seas (Hs 0.15–0.3 m)", trial: panel, kind: Psd("acc_bow"), x_max: 10.0, thesis_says: "no response below 4 Hz; energy concentrated around 6 Hz", claims: six("acc_bow") },
        Entry { id: "fig2_19", thesis: "2.19", caption: "Vertical acceleration near the centre of gravity, panel craft, 45 kn", trial: panel, kind: Psd("acc_cg"), x_max: 10.0, thesis_says: "a smaller, broader response between 4.5 and 8.5 Hz than at bow and stern (pitch)", claims: vec![(WeakerThan("acc_cg", "acc_bow", 5.5, 6.5, 0.35), true)] },
        Entry { id: "fig2_20", thesis: "2.20", caption: "Vertical acceleration at the stern, panel craft, 45 kn", trial: panel, kind: Psd("acc_stern"), x_max: 10.0, thesis_says: "energy concentrated around 6 Hz", claims: six("acc_stern") },
        Entry { id: "fig2_21", thesis: "2.21", caption: "Cushion pressure at the bow, panel craft, 45 kn", trial: panel, kind: Psd("p_fwd"), x_max: 10.0, thesis_says: "energy around 6 Hz", claims: six("p_fwd") },
        Entry { id: "fig2_22", thesis: "2.22", caption: "Cushion pressure at the cushion centre, panel craft, 45 kn", trial: panel, kind: Psd("p_mid"), x_max: 10.0, thesis_says: "energy around 6 Hz, smaller than at the stern", claims: vec![(WeakerThan("p_mid", "p_aft", 5.5, 6.5, 1.0), true)] },
        Entry { id: "fig2_23", thesis: "2.23", caption: "Cushion pressure at the stern, panel craft, 45 kn", trial: panel, kind: Psd("p_aft"), x_max: 10.0, thesis_says: "energy around 6 Hz; greater at the stern than at the bow and the middle", claims: vec![(PeakIn("p_aft", 5.0, 6.8), true), (WeakerThan("p_fwd", "p_aft", 0.5, 10.0, 1.0), true)] },
        Entry { id: "fig2_24", thesis: "2.24", caption: "Cross spectrum of the cushion pressure at the stern and at the bow, panel craft, 45 kn", trial: panel, kind: Cross("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "energy around 6 Hz; small phase difference below 4 Hz, rising from 0° to 180° between 4 and 5.5 Hz, about 180° from 5.5 to 10 Hz", claims: vec![(PeakIn("cross", 5.4, 6.8), true), (Phase(1.0, 3.5, 0.0, 40.0), true), (Phase(5.5, 9.0, 180.0, 35.0), true)] },
        Entry { id: "fig2_25", thesis: "2.25", caption: "Coherence of the cushion pressure at the stern and at the bow, panel craft, 45 kn", trial: panel, kind: Coherence("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "almost coherent from 1 to 4 Hz and from 5.5 to 10 Hz", claims: vec![(MeanCoherence(5.5, 9.0, 0.85), true), (CoherentIn(1.0, 4.0, 0.9), true)] },
        Entry { id: "fig2_26", thesis: "2.26", caption: "Vertical acceleration at bow and stern and their phase, panel craft, zero speed, calm water", trial: panel0, kind: PsdPairPhase("acc_bow", "acc_stern"), x_max: 10.0, thesis_says: "a narrow peak at 2 Hz with zero phase difference (a self-excited oscillation), almost no energy elsewhere; much larger at the bow than at the stern (pitch about a point near the stern)", claims: vec![(DominantIn("acc_bow", 1.5, 2.5), true), (Phase(1.5, 2.5, 0.0, 30.0), true), (WeakerThan("acc_stern", "acc_bow", 1.5, 2.5, 0.5), false)] },
        Entry { id: "fig2_27", thesis: "2.27", caption: "Cross spectrum of the cushion pressure at the bow and the stern, panel craft, zero speed", trial: panel0, kind: Cross("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "a narrow peak at 2 Hz with zero phase difference", claims: vec![(Phase(1.5, 2.5, 0.0, 30.0), true), (DominantIn("cross", 1.5, 2.5), true)] },
        Entry { id: "fig2_28", thesis: "2.28", caption: "Coherence of the cushion pressure at the bow and the stern, panel craft, zero speed", trial: panel0, kind: Coherence("p_aft", "p_fwd"), x_max: 10.0, thesis_says: "one around 2 Hz, less elsewhere, a coherence peak around 6 Hz", claims: vec![(CoherentIn(1.5, 2.5, 0.95), true), (CoherentIn(5.5, 6.5, 0.9), true)] },
    ]);
    v
}

/// Why the stand-in trials do not show a figure's statements that are marked not reproduced
/// (one line, for the figure's card and `figures/README.md`); `None` for a figure whose
/// statements all hold. The numbers are measured: trials/README.md and the tests named give how.
pub fn why_not(id: &str) -> Option<&'static str> {
    match id {
        // the bag pressure's ratio β(ω) to p_aft has one corner, G_tot/(2π(C_b + ∂V_b/∂p_b)) =
        // 0.37 Hz, so its phase above 2 Hz is atan(0.37/f): 4° at 5 Hz. A 30° lead at 4–6 Hz
        // from the same relation needs a corner near 2.9 Hz: a bag leak of 22 m³/s instead of
        // 1 m³/s (measured: 31° at 4–6 Hz, 28° at 10 Hz, but 59° and a std ratio 0.68 at 2 Hz).
        "fig2_16" => Some(
            "why: the model's bag is quasi-static (MODEL.md §10), so above 2 Hz its pressure is \
             within atan(0.37 Hz/f) of p_aft; 30° needs bag dynamics it leaves out",
        ),
        // the reference panel craft has its cushion centre at the CG, so the uniform pressure
        // has no pitch moment (tests/library/time_domain.rs moves it forward and measures the node)
        "fig2_26" => Some(
            "why: the reference craft is fore–aft symmetric (x_c = 0), so its 2 Hz cycle is \
             heave; a cushion centre 2 m forward of the CG gives stern/bow 0.55",
        ),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_figure_with_a_statement_not_reproduced_says_why_and_no_other_does() {
        for e in chapter2() {
            let missed = e.claims.iter().any(|(_, holds)| !holds);
            assert_eq!(missed, why_not(e.id).is_some(), "{}", e.id);
        }
    }
}
