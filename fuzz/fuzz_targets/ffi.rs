//! The C ABI fed random arguments: a simulation made from fuzzed parameters (or a fuzzed
//! scenario text), then a fuzzed sequence of calls. No call may panic through the boundary
//! (`MENISCUS_STATUS_PANIC`), crash or hang; errors are statuses.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meniscus_ffi::*;
use meniscus_fuzz::Bytes;
use std::mem::MaybeUninit;
use std::ptr;

fn ok(status: meniscus_status, call: &str) {
    assert_ne!(status, MENISCUS_STATUS_PANIC, "{call} panicked inside");
}

fuzz_target!(|data: &[u8]| {
    meniscus_fuzz::bound_memory();
    let mut b = Bytes(data);
    let mut sim: *mut meniscus_sim = ptr::null_mut();
    if b.u8() & 3 == 0 {
        // A scenario text: the rest of the input up to a NUL.
        let n = b.0.iter().position(|&c| c == 0).unwrap_or(b.0.len());
        let (text, rest) = b.0.split_at(n);
        // SAFETY: `text` is readable for its length; `sim` is writable.
        ok(
            unsafe { meniscus_sim_from_scenario(text.as_ptr().cast(), text.len(), &mut sim) },
            "meniscus_sim_from_scenario",
        );
        b = Bytes(rest);
    } else {
        let mut p = MaybeUninit::<meniscus_params>::zeroed();
        // SAFETY: writable for its size.
        let s = unsafe { meniscus_params_default(p.as_mut_ptr(), size_of::<meniscus_params>()) };
        assert_eq!(s, MENISCUS_STATUS_OK);
        // SAFETY: initialised by meniscus_params_default.
        let mut p = unsafe { p.assume_init() };
        p.particle_capacity = usize::from(b.u8()) + 1;
        p.cell_capacity = usize::from(b.u8()) * 16 + 1;
        if b.u8() & 1 == 1 {
            p.dim = u32::from(b.u8() % 4);
            p.periodic = [
                u32::from(b.u8() & 1),
                u32::from(b.u8() & 1),
                u32::from(b.u8() & 1),
            ];
            for a in 0..3 {
                p.box_lo[a] = b.num();
                p.box_hi[a] = b.num();
                p.gravity[a] = b.num();
            }
            p.h = b.num();
            p.eos_kt = b.num();
            p.eos_attraction = b.num();
            p.eos_covolume = b.num();
            p.eos_limit_fraction = b.num();
            p.dt = b.num();
        }
        // SAFETY: `p` is a full meniscus_params; `sim` is writable.
        ok(
            unsafe { meniscus_sim_new(&p, &mut sim) },
            "meniscus_sim_new",
        );
    }
    if sim.is_null() {
        return;
    }
    for _ in 0..32 {
        if b.is_empty() {
            break;
        }
        // SAFETY (every call below): `sim` is a live handle, every pointer points at a local
        // of the size the call reads or writes.
        unsafe {
            match b.u8() % 12 {
                0 => {
                    let k = meniscus_kind {
                        mass: b.num(),
                        viscosity: b.num(),
                        mobile: u32::from(b.u8() & 1),
                    };
                    let mut id = 0u8;
                    ok(meniscus_sim_add_kind(sim, &k, &mut id), "add_kind");
                }
                1 => ok(
                    meniscus_sim_set_interaction(sim, b.u8() % 4, b.u8() % 4, b.num()),
                    "set_interaction",
                ),
                2 => {
                    let n = usize::from(b.u8() % 16);
                    let pos: Vec<f64> = (0..3 * n).map(|_| b.num()).collect();
                    let vel: Vec<f64> = (0..3 * n).map(|_| b.num()).collect();
                    let kinds: Vec<u8> = (0..n).map(|_| b.u8() % 4).collect();
                    let v = if b.u8() & 1 == 0 {
                        ptr::null()
                    } else {
                        vel.as_ptr()
                    };
                    ok(
                        meniscus_sim_add_particles(sim, n, pos.as_ptr(), v, kinds.as_ptr()),
                        "add_particles",
                    );
                }
                3 => ok(meniscus_sim_step(sim, u64::from(b.u8() % 3)), "step"),
                4 => ok(meniscus_sim_set_dt(sim, b.num()), "set_dt"),
                5 => {
                    let g = [b.num(), b.num(), b.num()];
                    ok(meniscus_sim_set_gravity(sim, g.as_ptr()), "set_gravity");
                }
                6 => {
                    let (pt, nm) = ([b.num(), b.num(), b.num()], [b.num(), b.num(), b.num()]);
                    ok(
                        meniscus_sim_add_plane(sim, pt.as_ptr(), nm.as_ptr(), ptr::null()),
                        "add_plane",
                    );
                }
                7 => {
                    let mut n = 0usize;
                    ok(meniscus_sim_len(sim, &mut n), "len");
                    let keep: Vec<u8> = (0..n).map(|_| b.u8() & 1).collect();
                    let mut removed = 0usize;
                    // Sometimes the wrong length, on purpose.
                    let len = if b.u8() & 7 == 0 { n + 1 } else { n };
                    let keep = if len > n {
                        [keep, vec![1]].concat()
                    } else {
                        keep
                    };
                    ok(
                        meniscus_sim_remove_particles(sim, keep.as_ptr(), len, &mut removed),
                        "remove_particles",
                    );
                }
                8 => ok(meniscus_sim_refresh(sim), "refresh"),
                9 => {
                    let mut n = 0usize;
                    ok(meniscus_sim_len(sim, &mut n), "len");
                    let mut out = vec![0.0; 3 * n];
                    // Sometimes too short, on purpose.
                    let len = if b.u8() & 3 == 0 {
                        out.len() / 2
                    } else {
                        out.len()
                    };
                    ok(
                        meniscus_sim_positions(sim, out.as_mut_ptr(), len),
                        "positions",
                    );
                }
                10 => {
                    let mut d = MaybeUninit::<meniscus_diagnostics>::zeroed();
                    ok(meniscus_sim_diagnostics(sim, d.as_mut_ptr()), "diagnostics");
                }
                _ => {
                    let (c, a) = ([b.num(), b.num(), b.num()], [b.num(), b.num(), b.num()]);
                    ok(
                        meniscus_sim_add_cylinder(
                            sim,
                            c.as_ptr(),
                            a.as_ptr(),
                            b.num(),
                            u32::from(b.u8() & 1),
                            ptr::null(),
                        ),
                        "add_cylinder",
                    );
                }
            }
        }
    }
    // SAFETY: a live handle, freed once.
    ok(unsafe { meniscus_sim_free(sim) }, "free");
});
