//! Messages of the library (warnings, notes) go to one sink: the host's,
//! when it set one (the solver prints them with OpenFOAM's `Info` and
//! `Warning`, through [`crate::ffi::rdem_set_log_callback`]), else standard
//! error with the prefix `rust-dem: ` (`rust-dem: warning: ` for warnings).
//! Library code never prints by itself.

use std::sync::Mutex;

/// How much a message matters.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// A note (what was read, what was done).
    Info = 0,
    /// Something the user should look at; the run goes on.
    Warning = 1,
}

/// A host's receiver of messages.
pub type Sink = Box<dyn Fn(Level, &str) + Send + Sync>;

/// The sink; a lock, so that the host receives one message at a time.
static SINK: Mutex<Option<Sink>> = Mutex::new(None);

/// Send the library's messages to `sink` from now on (None: standard error).
pub fn set_sink(sink: Option<Sink>) {
    let mut s = SINK.lock().unwrap_or_else(|e| e.into_inner());
    *s = sink;
}

/// Emit `msg` at `level`.
pub fn emit(level: Level, msg: &str) {
    let s = SINK.lock().unwrap_or_else(|e| e.into_inner());
    match s.as_ref() {
        Some(sink) => sink(level, msg),
        // Never a panic when standard error cannot be written (a log on
        // a full disk): the message is lost, the run goes on.
        None => {
            use std::io::Write as _;
            let _ = match level {
                Level::Info => writeln!(std::io::stderr(), "rust-dem: {msg}"),
                Level::Warning => writeln!(std::io::stderr(), "rust-dem: warning: {msg}"),
            };
        }
    }
}

/// Emit a warning.
pub fn warning(msg: &str) {
    emit(Level::Warning, msg);
}

/// Emit a note.
pub fn info(msg: &str) {
    emit(Level::Info, msg);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    #[test]
    fn messages_reach_the_sink_that_is_set() {
        let got = Arc::new(Mutex::new(Vec::new()));
        let g = got.clone();
        set_sink(Some(Box::new(move |l, m| g.lock().unwrap().push((l, m.to_string())))));
        warning("w1");
        info("i1");
        set_sink(None);
        let got = got.lock().unwrap();
        assert!(got.contains(&(Level::Warning, "w1".to_string())), "{got:?}");
        assert!(got.contains(&(Level::Info, "i1".to_string())), "{got:?}");
    }
}
