use cobble::craft::Craft;
use cobble::model::{Condition, Model, Output};
fn main() {
    for name in ["ses35_panel", "ses35_bag"] {
        let craft = Craft::load(std::path::Path::new(&format!("trials/crafts/{name}.toml"))).unwrap();
        let m = Model::new(&craft, &Condition::of_craft(&craft));
        let t = std::time::Instant::now();
        let lin = m.linearise(&craft.solver, None).unwrap();
        println!("{name}: {:?} in {:?}", lin, t.elapsed());
        println!("K3 {}", cobble::model::mean_flow::k3(&m.k, &lin));
        println!("xi {:?}", &cobble::model::mean_flow::modal_damping(&m.k, &lin)[..3]);
        let f = [2.0, 5.0, 6.0, 10.0];
        let rao = m.rao(&lin, &f).unwrap();
        for (lab, out) in [("p_aft", Output::Pressure{x:-12.0}), ("p_fwd", Output::Pressure{x:12.0}), ("p_bag", Output::BagPressure), ("acc_bow", Output::Acceleration{x:14.0}), ("eta3", Output::Heave)] {
            let h = m.transfer(&rao, &out);
            println!("  {lab:8} {}", h.iter().map(|c| format!("{:.4e} @ {:7.1}", c.norm(), c.arg().to_degrees())).collect::<Vec<_>>().join(" | "));
        }
    }
}
