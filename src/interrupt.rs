//! Stopping a long command cleanly. A [`Stop`] is a shared flag that training, evaluation and the
//! pipeline look at between units of work: at the next training checkpoint (every
//! `checkpoint_every` updates, where a resume continues exactly), before the next evaluation wave,
//! between stages. The commands use the Ctrl-C flag: the
//! first press sets it, so the run folder resumes with `--resume`; a second press ends the
//! process at once. Embedding programs and tests make their own flags.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// A stop request that can be shared between threads.
#[derive(Clone, Debug, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// A flag of its own, not set.
    pub fn new() -> Stop {
        Stop::default()
    }

    /// The process's Ctrl-C flag, installing the handler on first use; the first press prints
    /// that the run stops at its next checkpoint and continues with `--resume`.
    pub fn ctrl_c() -> Stop {
        Stop::ctrl_c_saying(
            "stopping at the next checkpoint; continue with --resume (Ctrl-C again to stop at once)",
        )
    }

    /// As [`Stop::ctrl_c`], the first press printing `interrupted: {what}` (what stopping means
    /// for the command that listens). The handler is installed once: the first call's `what`
    /// stands for the process.
    pub fn ctrl_c_saying(what: &'static str) -> Stop {
        let flag = ctrl_c_flag();
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            let installed = ctrlc::set_handler(move || {
                if ctrl_c_flag().0.swap(true, Ordering::SeqCst) {
                    eprintln!("\ninterrupted again: stopping now");
                    std::process::exit(130);
                }
                eprintln!("\ninterrupted: {what}");
            });
            if let Err(e) = installed {
                eprintln!("warning: Ctrl-C will not stop cleanly: {e}");
            }
        });
        flag
    }

    /// Whether a stop was asked for.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// Asks for a stop.
    pub fn request(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

fn ctrl_c_flag() -> Stop {
    static FLAG: OnceLock<Stop> = OnceLock::new();
    FLAG.get_or_init(Stop::new).clone()
}

/// Whether Ctrl-C was pressed (false when the handler was never installed).
pub fn ctrl_c_requested() -> bool {
    ctrl_c_flag().requested()
}
