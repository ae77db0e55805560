//! Ctrl-C handling: the first press asks the run loop to stop after the current step (it
//! then writes a checkpoint); a second press means "quit now". The binary installs the
//! handler with the `ctrlc` crate and exits on [`Press::Again`].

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
}

impl Interrupt {
    /// No press yet.
    pub const fn new() -> Self {
        Interrupt {
            stop: AtomicBool::new(false),
            presses: AtomicUsize::new(0),
        }
    }

    /// Records a press (from the signal handler's thread).
    pub fn press(&self) -> Press {
        if self.presses.fetch_add(1, Ordering::SeqCst) == 0 {
            self.stop.store(true, Ordering::SeqCst);
            Press::First
        } else {
            Press::Again
        }
    }

    /// The flag the run loop polls between steps.
    pub fn stop_flag(&self) -> &AtomicBool {
        &self.stop
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_press_stops_second_quits() {
        let i = Interrupt::new();
        assert!(!i.stop_flag().load(Ordering::SeqCst));
        assert_eq!(i.press(), Press::First);
        assert!(i.stop_flag().load(Ordering::SeqCst));
        assert_eq!(i.press(), Press::Again);
        assert_eq!(i.press(), Press::Again);
    }
}
