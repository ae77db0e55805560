//! Interruption: the first SIGINT (Ctrl-C) or SIGTERM asks the run driver to stop after the
//! current step, write a checkpoint and return; the command then exits with 130 (SIGINT) or
//! 143 (SIGTERM), the shell's codes for those signals, after printing the resume command. A
//! second signal means "quit now" and exits at once with the same code.
//!
//! The signals are received by a thread of [`signal_hook`]'s iterator, not in a signal
//! handler, so the messages are ordinary writes.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// What a press means.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Press {
    /// The first: stop after this step, with a checkpoint.
    First,
    /// Any later one: quit at once.
    Again,
}

/// The shared stop state.
#[derive(Debug, Default)]
pub struct Interrupt {
    stop: AtomicBool,
    presses: AtomicUsize,
    code: AtomicUsize,
}

/// The exit status after SIGINT.
pub const SIGINT_EXIT: u8 = 130;
/// The exit status after SIGTERM.
pub const SIGTERM_EXIT: u8 = 143;

impl Interrupt {
    /// No press yet.
    pub const fn new() -> Self {
        Interrupt {
            stop: AtomicBool::new(false),
            presses: AtomicUsize::new(0),
            code: AtomicUsize::new(0),
        }
    }

    /// Records a signal whose exit status is `code`.
    pub fn press(&self, code: u8) -> Press {
        if self.presses.fetch_add(1, Ordering::SeqCst) == 0 {
            self.code.store(usize::from(code), Ordering::SeqCst);
            self.stop.store(true, Ordering::SeqCst);
            Press::First
        } else {
            Press::Again
        }
    }

    /// The flag the run driver polls between steps.
    pub fn stop_flag(&self) -> &AtomicBool {
        &self.stop
    }

    /// The exit status the first signal asks for (`None` before any).
    pub fn exit_code(&self) -> Option<u8> {
        match self.code.load(Ordering::SeqCst) {
            0 => None,
            c => u8::try_from(c).ok(),
        }
    }

    /// Starts a thread that receives SIGINT and SIGTERM for `self` (a `'static`, the
    /// binary's one). Fails only if the signals cannot be caught.
    pub fn install(&'static self) -> std::io::Result<()> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
        std::thread::Builder::new()
            .name("meniscus-signals".into())
            .spawn(move || {
                for sig in signals.forever() {
                    let code = if sig == SIGTERM {
                        SIGTERM_EXIT
                    } else {
                        SIGINT_EXIT
                    };
                    match self.press(code) {
                        Press::First => crate::note!(
                            "stopping after this step and writing a checkpoint (once more to \
                             quit at once)"
                        ),
                        Press::Again => {
                            crate::note!("quitting now");
                            std::process::exit(i32::from(code));
                        }
                    }
                }
            })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_press_stops_second_quits() {
        let i = Interrupt::new();
        assert!(!i.stop_flag().load(Ordering::SeqCst));
        assert_eq!(i.exit_code(), None);
        assert_eq!(i.press(SIGTERM_EXIT), Press::First);
        assert!(i.stop_flag().load(Ordering::SeqCst));
        assert_eq!(i.press(SIGINT_EXIT), Press::Again);
        assert_eq!(i.exit_code(), Some(SIGTERM_EXIT));
    }
}
