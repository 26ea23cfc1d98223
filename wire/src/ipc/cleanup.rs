//! Listing what exists in the shared iceoryx2 resources (as `iox2 service list` would), and
//! cleaning up after crashed processes.

use super::Ipc;
use super::open::config;
use iceoryx2::prelude::*;

/// Removes what a domain may have left in `/dev/shm` and `/tmp/iceoryx2` after a crash (files
/// whose names contain the domain's hashed service ids cannot be told apart by name, so this
/// asks iceoryx2 to clean up dead nodes instead). Returns how many dead nodes were cleaned.
pub fn cleanup_dead_nodes() -> usize {
    let cfg = config();
    let mut n = 0;
    let _ = Node::<Ipc>::list(&cfg, |state| {
        if let NodeState::Dead(v) = state
            && v.try_remove_stale_resources().is_ok()
        {
            n += 1;
        }
        CallbackProgression::Continue
    });
    n
}

/// "PublishSubscribe quad::StateV1 history 1" from iceoryx2's debug form of a static config.
fn summarise_pattern(debug: &str) -> String {
    let kind = debug.split('(').next().unwrap_or(debug).to_string();
    let mut parts = vec![kind];
    for chunk in debug.split("payload: TypeDetail").skip(1) {
        if let Some(t) = chunk
            .split("data: \"")
            .nth(1)
            .and_then(|t| t.split('"').next())
        {
            parts.push(t.to_string());
        }
    }
    if let Some(h) = debug
        .split("history_size: ")
        .nth(1)
        .and_then(|t| t.split(',').next())
    {
        parts.push(format!("history {h}"));
    }
    parts.join(" ")
}

/// The services of a domain that exist now (as `iox2 service list` would show them).
pub fn list_services(domain: &str) -> Vec<String> {
    list_services_detailed(Some(domain))
        .into_iter()
        .map(|(n, _)| n)
        .collect()
}

/// Every `quad/...` service that exists now (of one domain, or of all), with its messaging
/// pattern; the same listing `iox2 service list` makes, with the same configuration.
pub fn list_services_detailed(domain: Option<&str>) -> Vec<(String, String)> {
    let prefix = match domain {
        Some(d) => format!("quad/{d}/"),
        None => "quad/".to_string(),
    };
    let mut out = Vec::new();
    let _ = Ipc::list(&config(), |s| {
        let name = s.static_details.name().to_string();
        if name.starts_with(&prefix) {
            out.push((
                name,
                summarise_pattern(&format!("{:?}", s.static_details.messaging_pattern())),
            ));
        }
        CallbackProgression::Continue
    });
    out.sort();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pattern_is_summarised_from_its_debug_form() {
        let debug = r#"PublishSubscribe(StaticConfig { max_subscribers: 8, history_size: 1, message_type_details: MessageTypeDetails { header: TypeDetail { variant: FixedSize, type_name: TypeName { data: "iceoryx2::Header" } }, payload: TypeDetail { variant: FixedSize, type_name: TypeName { data: "quad::StateV1" }, size: 256 } } })"#;
        assert_eq!(
            summarise_pattern(debug),
            "PublishSubscribe quad::StateV1 history 1"
        );
        assert_eq!(summarise_pattern("Event(StaticConfig { })"), "Event");
    }
}
