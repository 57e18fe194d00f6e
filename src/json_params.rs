//! Loading the JSON parameter files of `tress eval` with located, helpful errors.

use crate::error::{closest, read_text, CliError, CliResult};
use serde::de::DeserializeOwned;
use std::path::Path;

/// Reads and parses a JSON parameter file; errors carry `file:line:column` and, for an unknown
/// field, the closest known name.
pub fn load<T: DeserializeOwned>(path: &Path) -> CliResult<T> {
    let text = read_text(path, tress_io::limits::PARAMS_BYTES)?;
    parse(&text, &path.display().to_string())
}

/// Parses JSON text from `origin` (a file name for messages).
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> CliResult<T> {
    serde_json::from_str(text).map_err(|e| located(&e, origin))
}

/// Turns a serde_json error into `origin:line:column: message (did you mean ...)`.
pub fn located(e: &serde_json::Error, origin: &str) -> CliError {
    let full = e.to_string();
    let message = match full.rfind(" at line ") {
        Some(i) => &full[..i],
        None => &full,
    };
    let mut out = format!("{origin}:{}:{}: {message}", e.line(), e.column());
    if let Some(hint) = unknown_field_hint(message) {
        out.push_str(&hint);
    }
    CliError::new(out)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" message, suggests the closest name.
fn unknown_field_hint(message: &str) -> Option<String> {
    let rest = message
        .strip_prefix("unknown field `")
        .or_else(|| message.strip_prefix("unknown variant `"))?;
    let (name, rest) = rest.split_once('`')?;
    let known: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    let best = closest(name, known.iter().copied())?;
    Some(format!(" — did you mean `{best}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tress_shading::afc::AfcParams;

    #[test]
    fn unknown_field_gets_a_suggestion_and_a_location() {
        let e = parse::<AfcParams>("{\n  \"r\": {\"intensty\": 1}\n}", "p.json").unwrap_err();
        assert!(e.message.starts_with("p.json:2:"), "{}", e.message);
        assert!(
            e.message.contains("did you mean `intensity`"),
            "{}",
            e.message
        );
    }

    #[test]
    fn malformed_json_is_located() {
        let e = parse::<AfcParams>("{\"r\": {\"intensity\": }", "p.json").unwrap_err();
        assert!(e.message.starts_with("p.json:1:"), "{}", e.message);
    }
}
