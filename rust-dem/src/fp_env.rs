//! Floating-point traps off while the library computes.
//!
//! A host may run with floating-point exceptions trapped: OpenFOAM does
//! (`FOAM_SIGFPE`, on by default), so that an invalid operation, a division
//! by zero or an overflow kills the process with SIGFPE. The library checks
//! its own results instead (a non-finite particle is named in an error,
//! a setting that overflows is refused with its keyword), and it must reach
//! those checks: a trap inside it, or inside the formatting of its message,
//! gives the user a signal instead of the message. So every entry point of
//! the C ABI masks the exceptions on the calling thread and restores the
//! host's state on return ([`Masked`]), and the library's own worker threads
//! mask them once at start ([`mask_this_thread`]).
//!
//! On x86-64 this is the SSE control register (MXCSR), which all f64
//! arithmetic uses, and the x87 control word (used by some libm paths). On
//! other targets nothing is done.

#[cfg(target_arch = "x86_64")]
mod imp {
    use std::arch::asm;

    /// MXCSR exception-mask bits (invalid, denormal, divide by zero,
    /// overflow, underflow, precision).
    const SSE_MASKS: u32 = 0x1F80;
    /// The same six masks in the x87 control word.
    const X87_MASKS: u16 = 0x3F;

    /// The floating-point control state of the thread.
    #[derive(Clone, Copy)]
    pub struct State {
        pub(super) mxcsr: u32,
        pub(super) x87: u16,
    }

    pub fn get() -> State {
        let mut mxcsr: u32 = 0;
        let mut x87: u16 = 0;
        // SAFETY: stmxcsr and fnstcw only store the control registers into
        // the given locals.
        unsafe {
            asm!("stmxcsr [{}]", in(reg) &mut mxcsr, options(nostack, preserves_flags));
            asm!("fnstcw [{}]", in(reg) &mut x87, options(nostack, preserves_flags));
        }
        State { mxcsr, x87 }
    }

    pub fn set(s: State) {
        // SAFETY: ldmxcsr and fldcw load control registers from valid
        // values (one read by `get`, or it with mask bits added); they
        // change only how later floating-point operations report exceptions.
        // fnclex first clears the x87 exception flags, so that one raised
        // while masked does not trap once the host's masks are back.
        unsafe {
            asm!("ldmxcsr [{}]", in(reg) &s.mxcsr, options(nostack, preserves_flags));
            asm!("fnclex", "fldcw [{}]", in(reg) &s.x87, options(nostack, preserves_flags));
        }
    }

    /// `s` with every exception masked and no exception flag pending.
    pub fn masked(s: State) -> State {
        State { mxcsr: (s.mxcsr | SSE_MASKS) & !0x3F, x87: s.x87 | X87_MASKS }
    }

    /// True when every exception is masked in `s`.
    #[cfg(test)]
    pub fn all_masked(s: State) -> bool {
        s.mxcsr & SSE_MASKS == SSE_MASKS && s.x87 & X87_MASKS == X87_MASKS
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod imp {
    #[derive(Clone, Copy)]
    pub struct State;
    pub fn get() -> State {
        State
    }
    pub fn set(_: State) {}
    pub fn masked(s: State) -> State {
        s
    }
    #[cfg(test)]
    pub fn all_masked(_: State) -> bool {
        true
    }
}

/// Exceptions masked on this thread while the value lives; the thread's
/// previous control state (the host's traps) is restored when it drops, and
/// the exceptions raised meanwhile are discarded with it.
pub struct Masked(imp::State);

impl Masked {
    /// Mask every floating-point exception on this thread.
    pub fn new() -> Masked {
        let saved = imp::get();
        imp::set(imp::masked(saved));
        Masked(saved)
    }
}

impl Default for Masked {
    fn default() -> Self {
        Masked::new()
    }
}

impl Drop for Masked {
    fn drop(&mut self) {
        imp::set(self.0);
    }
}

/// Mask every floating-point exception on this thread for good (the
/// library's worker threads, at their start).
pub fn mask_this_thread() {
    imp::set(imp::masked(imp::get()));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// True when no floating-point exception is trapped on this thread.
    fn traps_masked() -> bool {
        imp::all_masked(imp::get())
    }

    #[test]
    fn masked_restores_the_previous_state() {
        let before = imp::get();
        {
            let _m = Masked::new();
            assert!(traps_masked());
            // An invalid operation raises a flag, not a trap.
            let x = std::hint::black_box(0.0f64);
            assert!((x / x).is_nan());
        }
        let after = imp::get();
        #[cfg(target_arch = "x86_64")]
        {
            assert_eq!(after.mxcsr & !0x3F, before.mxcsr & !0x3F);
            assert_eq!(after.x87, before.x87);
        }
        let _ = (before, after);
    }
}
