//! The documented thread-safety: different handles are independent on different threads,
//! handles may move between threads, and the handle-less last error is per thread.

use core::ptr;
use meniscus_ffi::*;

/// A handle that is moved to another thread (documented as allowed: one thread at a time).
struct Sim(*mut meniscus_sim);
// SAFETY: the C API allows a handle to move between threads; it is used by one at a time.
unsafe impl Send for Sim {}

fn make() -> Sim {
    // SAFETY: valid pointers throughout.
    unsafe {
        let mut p = core::mem::MaybeUninit::uninit();
        assert_eq!(
            meniscus_params_default(p.as_mut_ptr(), core::mem::size_of::<meniscus_params>()),
            MENISCUS_STATUS_OK
        );
        let mut p = p.assume_init();
        p.dim = 2;
        p.box_hi = [4.0, 4.0, 0.0];
        p.particle_capacity = 64;
        let mut sim = ptr::null_mut();
        assert_eq!(meniscus_sim_new(&p, &mut sim), MENISCUS_STATUS_OK);
        let kind = meniscus_kind {
            mass: 1.0,
            viscosity: 0.0,
            mobile: 1,
        };
        assert_eq!(
            meniscus_sim_add_kind(sim, &kind, ptr::null_mut()),
            MENISCUS_STATUS_OK
        );
        assert_eq!(
            meniscus_sim_set_interaction(sim, 0, 0, 0.01),
            MENISCUS_STATUS_OK
        );
        let mut pos = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                pos.extend([1.0 + 0.2 * i as f64, 1.0 + 0.2 * j as f64, 0.0]);
            }
        }
        let kinds = [0u8; 64];
        let s = meniscus_sim_add_particles(sim, 64, pos.as_ptr(), ptr::null(), kinds.as_ptr());
        assert_eq!(s, MENISCUS_STATUS_OK);
        Sim(sim)
    }
}

fn run(sim: Sim) -> Vec<u64> {
    // SAFETY: a live handle, used by this thread only, freed once.
    unsafe {
        assert_eq!(meniscus_sim_step(sim.0, 20), MENISCUS_STATUS_OK);
        let mut out = vec![0.0; 3 * 64];
        assert_eq!(
            meniscus_sim_positions(sim.0, out.as_mut_ptr(), out.len()),
            MENISCUS_STATUS_OK
        );
        assert_eq!(meniscus_sim_free(sim.0), MENISCUS_STATUS_OK);
        out.iter().map(|x| x.to_bits()).collect()
    }
}

fn thread_error() -> String {
    let mut buf = [0u8; MENISCUS_MESSAGE_CAPACITY + 1];
    // SAFETY: a valid buffer of `buf.len()` bytes.
    let s = unsafe {
        meniscus_last_error(
            ptr::null(),
            buf.as_mut_ptr().cast(),
            buf.len(),
            ptr::null_mut(),
        )
    };
    assert_eq!(s, MENISCUS_STATUS_OK);
    std::ffi::CStr::from_bytes_until_nul(&buf)
        .unwrap()
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn handles_on_different_threads_are_independent_and_deterministic() {
    let (a, b) = (make(), make());
    let ta = std::thread::spawn(move || run(a));
    let tb = std::thread::spawn(move || run(b));
    let (a, b) = (ta.join().unwrap(), tb.join().unwrap());
    assert_eq!(a, b);
    assert_eq!(a, run(make()));
}

#[test]
fn the_handle_less_last_error_is_per_thread() {
    // SAFETY: NULL `out` is a documented failure.
    let s = unsafe { meniscus_sim_new(ptr::null(), ptr::null_mut()) };
    assert_eq!(s, MENISCUS_STATUS_NULL_PARAMETER);
    assert!(thread_error().contains("out"));
    let other = std::thread::spawn(thread_error).join().unwrap();
    assert_eq!(other, "");
}

#[test]
fn ids_are_a_permutation_that_follows_the_particles() {
    let sim = make();
    // SAFETY: a live handle used by this thread only, freed once; buffers of the stated sizes.
    unsafe {
        let mut ids = vec![u32::MAX; 64];
        assert_eq!(
            meniscus_sim_ids(sim.0, ids.as_mut_ptr(), ids.len()),
            MENISCUS_STATUS_OK
        );
        // Before any step, in the order of adding.
        assert_eq!(ids, (0..64).collect::<Vec<u32>>());
        assert_eq!(meniscus_sim_step(sim.0, 20), MENISCUS_STATUS_OK);
        assert_eq!(
            meniscus_sim_ids(sim.0, ids.as_mut_ptr(), ids.len()),
            MENISCUS_STATUS_OK
        );
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..64).collect::<Vec<u32>>());
        // The cell sort moved particles: the ids are no longer in index order.
        assert_ne!(ids, sorted);
        assert_eq!(
            meniscus_sim_ids(sim.0, ids.as_mut_ptr(), 63),
            MENISCUS_STATUS_BUFFER_TOO_SMALL
        );
        assert_eq!(meniscus_sim_free(sim.0), MENISCUS_STATUS_OK);
    }
}

#[test]
fn a_thread_count_past_the_limit_is_refused_at_once() {
    let sim = make();
    let start = std::time::Instant::now();
    for threads in [usize::MAX, MENISCUS_MAX_THREADS + 1] {
        // SAFETY: a live handle.
        let s = unsafe { meniscus_sim_set_threads(sim.0, threads) };
        assert_eq!(s, MENISCUS_STATUS_INVALID_PARAMETER, "{threads}");
    }
    assert!(start.elapsed() < std::time::Duration::from_secs(1));
    // The handle still steps (serially, as before).
    let bits = run(sim);
    assert_eq!(bits, run(make()));
}

#[test]
fn a_far_coordinate_on_a_periodic_axis_is_refused() {
    // SAFETY: valid pointers throughout; arrays of one particle; the handle freed once.
    unsafe {
        let mut p = core::mem::MaybeUninit::uninit();
        assert_eq!(
            meniscus_params_default(p.as_mut_ptr(), core::mem::size_of::<meniscus_params>()),
            MENISCUS_STATUS_OK
        );
        let mut p = p.assume_init();
        p.dim = 2;
        // Not a power of two: `l * floor((x - lo) / l)` overflows for x = -DBL_MAX (with
        // l = 4 it is exact and -DBL_MAX wraps to 0, which is right).
        p.box_hi = [3.0, 3.0, 0.0];
        p.particle_capacity = 4;
        let mut sim = ptr::null_mut();
        assert_eq!(meniscus_sim_new(&p, &mut sim), MENISCUS_STATUS_OK);
        let kind = meniscus_kind {
            mass: 1.0,
            viscosity: 0.0,
            mobile: 1,
        };
        assert_eq!(
            meniscus_sim_add_kind(sim, &kind, ptr::null_mut()),
            MENISCUS_STATUS_OK
        );
        for pos in [[-f64::MAX, 1.0, 0.0], [1.0, -f64::MAX, 0.0]] {
            let s = meniscus_sim_add_particles(sim, 1, pos.as_ptr(), ptr::null(), [0u8].as_ptr());
            assert_eq!(s, MENISCUS_STATUS_INVALID_PARAMETER, "{pos:?}");
        }
        let mut n = 1;
        assert_eq!(meniscus_sim_len(sim, &mut n), MENISCUS_STATUS_OK);
        assert_eq!(n, 0);
        let pos = [1.0, 1.0, 0.0];
        let s = meniscus_sim_add_particles(sim, 1, pos.as_ptr(), ptr::null(), [0u8].as_ptr());
        assert_eq!(s, MENISCUS_STATUS_OK);
        assert_eq!(meniscus_sim_step(sim, 2), MENISCUS_STATUS_OK);
        assert_eq!(meniscus_sim_free(sim), MENISCUS_STATUS_OK);
    }
}
