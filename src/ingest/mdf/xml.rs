//! The XML of MDF4 comment blocks (`##MD`): the top-level `TX` text and `<e name="…">` properties.

/// The top-level `TX` text of an MDF XML comment and its `<e name="…">` properties.
pub(super) fn xml_properties(xml: &str) -> (String, Vec<(String, String)>) {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut depth = 0usize;
    let mut tx: Option<String> = None;
    let mut in_tx = false;
    let mut prop: Option<(String, String)> = None;
    let mut props = Vec::new();
    let push =
        |in_tx: bool, prop: &mut Option<(String, String)>, tx: &mut Option<String>, s: &str| {
            if let Some((_, v)) = prop {
                v.push_str(s);
            } else if in_tx {
                tx.get_or_insert_with(String::new).push_str(s);
            }
        };
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) => {
                depth += 1;
                match e.name().as_ref() {
                    b"TX" if depth == 2 => in_tx = true,
                    b"e" => {
                        let name = e
                            .try_get_attribute("name")
                            .ok()
                            .flatten()
                            .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()));
                        prop = name.map(|n| (n, String::new()));
                    }
                    _ => {}
                }
            }
            Ok(Event::End(e)) => {
                match e.name().as_ref() {
                    b"TX" if depth == 2 => in_tx = false,
                    b"e" => props.extend(prop.take().map(|(k, v)| (k, v.trim().to_string()))),
                    _ => {}
                }
                depth = depth.saturating_sub(1);
            }
            Ok(Event::Text(t)) => {
                if let Ok(s) = t.decode() {
                    push(in_tx, &mut prop, &mut tx, &s);
                }
            }
            Ok(Event::CData(t)) => {
                if let Ok(s) = t.decode() {
                    push(in_tx, &mut prop, &mut tx, &s);
                }
            }
            Ok(Event::GeneralRef(r)) => {
                let c = r
                    .resolve_char_ref()
                    .ok()
                    .flatten()
                    .map(String::from)
                    .or_else(|| {
                        r.decode().ok().and_then(|n| {
                            quick_xml::escape::resolve_predefined_entity(&n).map(str::to_string)
                        })
                    });
                if let Some(c) = c {
                    push(in_tx, &mut prop, &mut tx, &c);
                }
            }
            Ok(Event::Eof) | Err(_) => break,
            _ => {}
        }
    }
    // not XML at all: the text itself
    let tx = tx.unwrap_or_else(|| {
        if xml.trim_start().starts_with('<') {
            String::new()
        } else {
            xml.to_string()
        }
    });
    (tx.trim().to_string(), props)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_comments() {
        let (tx, props) = xml_properties(
            "<HDcomment><TX>sea trial &amp; more</TX><common_properties><e name=\"speed_kn\">45</e><e name=\"craft\" type=\"string\">ses35</e></common_properties></HDcomment>",
        );
        assert_eq!(tx, "sea trial & more");
        assert_eq!(
            props,
            vec![
                ("speed_kn".to_string(), "45".to_string()),
                ("craft".to_string(), "ses35".to_string())
            ]
        );
        assert_eq!(xml_properties("plain text").0, "plain text");
    }
}
