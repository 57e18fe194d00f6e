//! Phase timings on stderr when `TRESS_RENDER_TIMING` is set (for finding serial fractions).

use std::sync::OnceLock;
use std::time::Instant;

fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("TRESS_RENDER_TIMING").is_some())
}

/// Prints the time since the previous mark under each phase name.
pub(crate) struct Phases {
    last: Option<Instant>,
}

impl Phases {
    /// Starts timing (does nothing unless `TRESS_RENDER_TIMING` is set).
    pub fn start() -> Phases {
        Phases {
            last: enabled().then(Instant::now),
        }
    }

    /// Prints the time since the previous mark (or the start) as `name`.
    pub fn mark(&mut self, name: &str) {
        if let Some(t) = self.last {
            let now = Instant::now();
            eprintln!("  {name}: {:.2} ms", (now - t).as_secs_f64() * 1e3);
            self.last = Some(now);
        }
    }

    /// Prints a line made by `text` (only when timing is on, so `text` costs nothing else).
    pub fn note(&self, text: impl FnOnce() -> String) {
        if self.last.is_some() {
            eprintln!("  {}", text());
        }
    }
}
