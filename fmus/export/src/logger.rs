//! Logging through the host's callback only (never stdout/stderr): FMI 2.0's
//! fmi2CallbackLogger or FMI 3.0's fmi3LogMessageCallback.

use crate::xml::LOG_CATEGORIES;
use crate::Status;
use drape_fmi2::abi::{fmi2CallbackLogger, fmi2ComponentEnvironment};
use drape_fmi3::abi::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status, fmi3String};
use std::ffi::CString;

/// The host's logging callback, of the FMI version the instance was made with.
#[derive(Clone, Copy)]
pub(crate) enum Callback {
    None,
    /// Instance name passed, message a printf format (`%` escaped).
    Fmi2(fmi2CallbackLogger),
    /// No instance name, message plain text.
    Fmi3(unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)),
}

impl Callback {
    pub(crate) fn fmi2(cb: Option<fmi2CallbackLogger>) -> Callback {
        cb.map_or(Callback::None, Callback::Fmi2)
    }
    pub(crate) fn fmi3(cb: fmi3LogMessageCallback) -> Callback {
        cb.map_or(Callback::None, Callback::Fmi3)
    }
}

/// Per-instance logger: the host's callback plus the debug-logging switches.
pub struct Logger {
    callback: Callback,
    env: fmi2ComponentEnvironment,
    name: CString,
    name_str: String,
    debug: bool,
    /// Enabled categories when debug logging is on; `None` = all.
    categories: Option<Vec<String>>,
}

/// FMI's message argument is a printf format: make `%` literal.
pub fn escape_percent(msg: &str) -> String {
    msg.replace('%', "%%")
}

fn cstring_lossy(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).unwrap_or_default()
}

impl Logger {
    pub(crate) fn new(
        callback: Callback,
        env: fmi2ComponentEnvironment,
        name: &str,
        debug: bool,
    ) -> Logger {
        Logger {
            callback,
            env,
            name: cstring_lossy(name),
            name_str: name.to_string(),
            debug,
            categories: None,
        }
    }

    /// A logger with no host callback (in-process use of a model, e.g. benchmarks).
    pub fn silent(name: &str) -> Logger {
        Logger::new(Callback::None, std::ptr::null_mut(), name, false)
    }

    pub fn instance_name(&self) -> &str {
        &self.name_str
    }

    /// Switch debug logging; an empty list enables every category. Unknown names are returned.
    pub(crate) fn set_debug(&mut self, on: bool, cats: Vec<String>) -> Vec<String> {
        let unknown: Vec<String> = cats
            .iter()
            .filter(|c| !LOG_CATEGORIES.iter().any(|(n, _)| n == c))
            .cloned()
            .collect();
        self.debug = on;
        self.categories = if cats.is_empty() { None } else { Some(cats) };
        unknown
    }

    fn enabled(&self, status: Status, category: &str) -> bool {
        // Errors are always reported: hosts rely on them to explain a failed call.
        if status >= Status::Error {
            return true;
        }
        let listed = |c: &str| {
            self.categories
                .as_ref()
                .is_none_or(|v| v.iter().any(|x| x == c))
        };
        match category {
            // Warnings, discards and limit events are shown unless debug logging narrows
            // the categories.
            "logStatusWarning" | "logStatusDiscard" | crate::xml::LOG_LIMITS => {
                !self.debug || listed(category)
            }
            _ => self.debug && listed(category),
        }
    }

    /// Send one message to the host (if it gave a logger and the category is enabled).
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        if !self.enabled(status, category) {
            return;
        }
        if matches!(self.callback, Callback::None) {
            return;
        }
        let cat = cstring_lossy(category);
        // SAFETY: the host promised a valid logger for the instance's lifetime; all
        // pointers are valid NUL-terminated strings for the duration of the call.
        match self.callback {
            Callback::None => {}
            Callback::Fmi2(cb) => {
                let m = cstring_lossy(&escape_percent(msg));
                unsafe {
                    cb(
                        self.env,
                        self.name.as_ptr(),
                        status as i32,
                        cat.as_ptr(),
                        m.as_ptr(),
                    )
                };
            }
            Callback::Fmi3(cb) => {
                let m = cstring_lossy(msg);
                unsafe { cb(self.env, status as i32, cat.as_ptr(), m.as_ptr()) };
            }
        }
    }

    pub fn error(&self, msg: &str) {
        self.log(Status::Error, "logStatusError", msg);
    }

    pub fn fatal(&self, msg: &str) {
        self.log(Status::Fatal, "logStatusFatal", msg);
    }

    /// Log an FMI call (category logCalls). Checked first with one branch: it runs on
    /// every call.
    #[inline]
    pub fn call(&self, msg: &str) {
        if self.debug {
            self.log(Status::Ok, "logCalls", msg);
        }
    }
}
