//! Where two configs (or any two JSON records) differ: the first key, with what differs there, so
//! that a resume refused for another config names the key to restore.

use serde_json::Value;

/// The first key (dotted, with `[i]` for array entries) at which `now` differs from `then`, the
/// checkpoint's record, with what differs there.
pub fn first_difference(now: &Value, then: &Value) -> Option<(String, String)> {
    walk(now, then, "")
}

fn walk(now: &Value, then: &Value, key: &str) -> Option<(String, String)> {
    let sub = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match (now, then) {
        (Value::Object(a), Value::Object(b)) => a
            .iter()
            .find_map(|(k, v)| match b.get(k) {
                Some(w) => walk(v, w, &sub(k)),
                None => Some((sub(k), "absent in the checkpoint's config".into())),
            })
            .or_else(|| {
                b.keys()
                    .find(|k| !a.contains_key(*k))
                    .map(|k| (sub(k), "set in the checkpoint's config, absent here".into()))
            }),
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => a
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (v, w))| walk(v, w, &format!("{key}[{i}]"))),
        (Value::Array(a), Value::Array(b)) => Some((
            key.to_string(),
            format!(
                "{} entries here, {} in the checkpoint's config",
                a.len(),
                b.len()
            ),
        )),
        _ => (now != then).then(|| {
            (
                key.to_string(),
                format!("{now} here, {then} in the checkpoint's config"),
            )
        }),
    }
}
