//! The craft file parser and its physical checks on arbitrary text; a craft that passes them
//! must build a model and converge or fail with a model error, never panic.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match cobble::craft::Craft::parse(text, std::path::Path::new("fuzz.toml")) {
        Ok(craft) => {
            let cond = cobble::model::Condition::of_craft(&craft);
            let model = cobble::model::Model::new(&craft, &cond);
            // a bounded check: the mean state only (the full iteration is the model's tests')
            let _ = model.linearisation_at([0.05, 0.05]);
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "multi-line error: {e}"),
    }
});
