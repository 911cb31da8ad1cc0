//! Keeping a helper thread off its creator's core. A new thread starts on its creator's core
//! and may share it for a scheduler tick or more before it is moved: on the 2-core machine
//! this project is measured on, two threads that each compute for 8 ms took 12 ms together,
//! and `simulate` case (b) ran 8-9 ms with its writer thread sharing the engine's core about
//! 3.5 ms of that (both threads' run-queue waits in `/proc/thread-self/schedstat`). A thread
//! that asks to leave its creator's core runs beside it at once, and, woken by its creator,
//! is not moved onto the creator's core. On other systems this does nothing.

/// The core the calling thread runs on, where the system says.
pub fn current_core() -> Option<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: sched_getcpu takes no arguments and only returns a number.
        let c = unsafe { libc::sched_getcpu() };
        usize::try_from(c).ok()
    }
    #[cfg(not(target_os = "linux"))]
    {
        None
    }
}

/// While held, keeps the calling thread off one core (where it may run elsewhere); the
/// thread's own set of cores is restored when it is dropped.
pub struct Away {
    #[cfg(target_os = "linux")]
    original: libc::cpu_set_t,
}

/// Moves the calling thread off `core` if it may run on another, until the returned guard
/// is dropped. `None` (and nothing changed) where it may not or the system refuses.
pub fn away_from(core: usize) -> Option<Away> {
    #[cfg(target_os = "linux")]
    {
        let size = std::mem::size_of::<libc::cpu_set_t>();
        // SAFETY: cpu_set_t is plain data (all zeros is the empty set); the calls get a
        // pointer to it and its true size, and 0 names the calling thread.
        unsafe {
            let mut original: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, size, &mut original) != 0 {
                return None;
            }
            if core >= 8 * size || !libc::CPU_ISSET(core, &original) {
                return None;
            }
            if libc::CPU_COUNT(&original) < 2 {
                return None;
            }
            let mut others = original;
            libc::CPU_CLR(core, &mut others);
            if libc::sched_setaffinity(0, size, &others) != 0 {
                return None;
            }
            Some(Away { original })
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = core;
        None
    }
}

impl Drop for Away {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        // SAFETY: as in `away_from`; a refusal leaves the thread off one core, which is
        // harmless.
        unsafe {
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &self.original);
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// The calling thread's set of cores.
    fn allowed() -> libc::cpu_set_t {
        // SAFETY: as in `away_from`.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            assert_eq!(
                libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set),
                0
            );
            set
        }
    }

    #[test]
    fn a_thread_sent_away_runs_elsewhere_and_gets_its_cores_back() {
        std::thread::spawn(|| {
            let before = allowed();
            // SAFETY: CPU_COUNT only reads the set.
            let cores = unsafe { libc::CPU_COUNT(&before) };
            let here = current_core().expect("Linux names the core");
            let away = away_from(here);
            if cores < 2 {
                assert!(away.is_none(), "one core: nowhere to go");
                return;
            }
            assert!(away.is_some());
            // sched_setaffinity moves the caller off a core it no longer allows at once.
            assert_ne!(current_core(), Some(here));
            // SAFETY: as above.
            assert!(!unsafe { libc::CPU_ISSET(here, &allowed()) });
            drop(away);
            let after = allowed();
            // SAFETY: CPU_EQUAL only reads the sets.
            assert!(unsafe { libc::CPU_EQUAL(&before, &after) });
        })
        .join()
        .unwrap();
    }

    #[test]
    fn a_core_the_thread_may_not_use_is_refused() {
        assert!(away_from(usize::MAX).is_none());
        assert!(away_from(8 * std::mem::size_of::<libc::cpu_set_t>()).is_none());
    }
}
