//! Steps a small 2D simulation in static memory without std or alloc.
#![no_std]

use core::panic::PanicInfo;
use meniscus_core::prelude::*;

static mut STORE: FixedStorage<64, 64> = FixedStorage::new();

/// Runs `steps` steps of a small lattice of liquid; returns the particle count, or -1.
#[unsafe(no_mangle)]
pub extern "C" fn meniscus_no_std_check(steps: u32) -> i32 {
    // SAFETY: this demo function is the only user of STORE and is not reentrant.
    let store = unsafe { &mut *core::ptr::addr_of_mut!(STORE) };
    let config = Config::periodic_box(Dim::Two, DVec3::ZERO, DVec3::new(3.0, 3.0, 0.0));
    let Ok(mut sim) = Simulation::new(config, store.buffers()) else {
        return -1;
    };
    let Ok(water) = sim.add_kind(Kind::fluid(1.0, 1.0)) else {
        return -1;
    };
    for j in 0..7 {
        for i in 0..7 {
            let p = DVec3::new(0.2 + 0.4 * i as f64, 0.2 + 0.4 * j as f64, 0.0);
            if sim.add_particle(Particle::at_rest(p, water)).is_err() {
                return -1;
            }
        }
    }
    if sim.run(steps as u64).is_err() {
        return -1;
    }
    sim.len() as i32
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

/// The precompiled `core` refers to the unwinding personality even with `panic = "abort"`;
/// nothing unwinds here, so a C program linking this library gets an empty one.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}
