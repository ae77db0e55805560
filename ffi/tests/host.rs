//! Scenario files, checkpoints and threads through the C ABI (the `host` feature):
//! `cargo test -p meniscus-ffi --features host`.
#![cfg(feature = "host")]

use core::ptr;
use meniscus_ffi::*;
use std::ffi::CString;

fn last_error(sim: *const meniscus_sim) -> String {
    let mut buf = [0u8; MENISCUS_MESSAGE_CAPACITY + 1];
    // SAFETY: a valid buffer; `sim` is NULL or live.
    unsafe { meniscus_last_error(sim, buf.as_mut_ptr().cast(), buf.len(), ptr::null_mut()) };
    std::ffi::CStr::from_bytes_until_nul(&buf)
        .unwrap()
        .to_string_lossy()
        .into_owned()
}

fn from_scenario(text: &str) -> Result<*mut meniscus_sim, (meniscus_status, String)> {
    let mut sim = ptr::null_mut();
    // SAFETY: `text` is valid for its length; `sim` is writable.
    let s = unsafe { meniscus_sim_from_scenario(text.as_ptr().cast(), text.len(), &mut sim) };
    if s == MENISCUS_STATUS_OK {
        Ok(sim)
    } else {
        assert!(sim.is_null());
        Err((s, last_error(ptr::null())))
    }
}

fn quickstart() -> *mut meniscus_sim {
    from_scenario(meniscus::scenario::builtin::text("drop-2d").unwrap()).unwrap()
}

fn step(sim: *mut meniscus_sim, n: u64) {
    // SAFETY: live handle.
    let s = unsafe { meniscus_sim_step(sim, n) };
    assert_eq!(s, MENISCUS_STATUS_OK, "{}", last_error(sim));
}

fn state_bits(sim: *const meniscus_sim) -> (u64, Vec<u64>) {
    // SAFETY: live handle, buffers of the reported sizes.
    unsafe {
        let mut n = 0;
        assert_eq!(meniscus_sim_len(sim, &mut n), MENISCUS_STATUS_OK);
        let mut pos = vec![0.0; 3 * n];
        let mut vel = vec![0.0; 3 * n];
        assert_eq!(
            meniscus_sim_positions(sim, pos.as_mut_ptr(), pos.len()),
            MENISCUS_STATUS_OK
        );
        assert_eq!(
            meniscus_sim_velocities(sim, vel.as_mut_ptr(), vel.len()),
            MENISCUS_STATUS_OK
        );
        let mut d = core::mem::MaybeUninit::uninit();
        assert_eq!(
            meniscus_sim_diagnostics(sim, d.as_mut_ptr()),
            MENISCUS_STATUS_OK
        );
        let bits = pos.iter().chain(&vel).map(|x| x.to_bits()).collect();
        (d.assume_init().steps, bits)
    }
}

fn free(sim: *mut meniscus_sim) {
    // SAFETY: live handle, freed once.
    assert_eq!(unsafe { meniscus_sim_free(sim) }, MENISCUS_STATUS_OK);
}

fn tmp(name: &str) -> CString {
    let p = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    CString::new(p.to_str().unwrap()).unwrap()
}

#[test]
fn a_checkpoint_written_from_c_continues_bit_for_bit() {
    let a = quickstart();
    step(a, 3);
    let path = tmp("ffi-quickstart.ckpt");
    // SAFETY: live handle, NUL-terminated path, writable out.
    let b = unsafe {
        assert_eq!(
            meniscus_sim_save_checkpoint(a, path.as_ptr()),
            MENISCUS_STATUS_OK
        );
        let mut b = ptr::null_mut();
        assert_eq!(
            meniscus_sim_load_checkpoint(path.as_ptr(), &mut b),
            MENISCUS_STATUS_OK
        );
        b
    };
    assert_eq!(state_bits(a), state_bits(b));
    step(a, 3);
    step(b, 3);
    let (steps, bits) = state_bits(a);
    assert_eq!(steps, 6);
    assert_eq!((steps, bits), state_bits(b));
    free(a);
    free(b);
}

#[test]
fn threads_change_no_bit() {
    let (serial, threaded) = (quickstart(), quickstart());
    // SAFETY: live handle.
    assert_eq!(
        unsafe { meniscus_sim_set_threads(threaded, 2) },
        MENISCUS_STATUS_OK
    );
    step(serial, 4);
    step(threaded, 4);
    assert_eq!(state_bits(serial), state_bits(threaded));
    free(serial);
    free(threaded);
}

#[test]
fn a_simulation_from_parameters_checkpoints_with_its_walls() {
    // SAFETY: valid pointers throughout; handles freed once.
    unsafe {
        let mut p = core::mem::MaybeUninit::uninit();
        assert_eq!(
            meniscus_params_default(p.as_mut_ptr(), core::mem::size_of::<meniscus_params>()),
            MENISCUS_STATUS_OK
        );
        let mut p = p.assume_init();
        p.dim = 2;
        p.box_hi = [4.0, 4.0, 0.0];
        p.periodic = [0, 1, 0];
        p.particle_capacity = 2;
        let mut a = ptr::null_mut();
        assert_eq!(meniscus_sim_new(&p, &mut a), MENISCUS_STATUS_OK);
        let kind = meniscus_kind {
            mass: 1.0,
            viscosity: 0.5,
            mobile: 1,
        };
        assert_eq!(
            meniscus_sim_add_kind(a, &kind, ptr::null_mut()),
            MENISCUS_STATUS_OK
        );
        let (point, normal) = ([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let s = meniscus_sim_add_plane(a, point.as_ptr(), normal.as_ptr(), ptr::null());
        assert_eq!(s, MENISCUS_STATUS_OK);
        let pos = [0.7, 1.0, 0.0, 1.2, 1.1, 0.0];
        let vel = [-1.0, 0.0, 0.0, 0.3, 0.0, 0.0];
        let s = meniscus_sim_add_particles(a, 2, pos.as_ptr(), vel.as_ptr(), [0u8; 2].as_ptr());
        assert_eq!(s, MENISCUS_STATUS_OK);
        step(a, 10);
        let path = tmp("ffi-params.ckpt");
        assert_eq!(
            meniscus_sim_save_checkpoint(a, path.as_ptr()),
            MENISCUS_STATUS_OK
        );
        let mut b = ptr::null_mut();
        assert_eq!(
            meniscus_sim_load_checkpoint(path.as_ptr(), &mut b),
            MENISCUS_STATUS_OK
        );
        step(a, 30);
        step(b, 30);
        assert_eq!(state_bits(a), state_bits(b));
        free(a);
        free(b);
    }
}

#[test]
fn invalid_scenarios_and_checkpoints_get_their_statuses() {
    let (s, msg) = from_scenario("dim = [").unwrap_err();
    assert_eq!(s, MENISCUS_STATUS_INVALID_SCENARIO);
    assert!(!msg.is_empty());
    let (s, msg) = from_scenario("name = \"x\"\ndim = 4\n").unwrap_err();
    assert_eq!(s, MENISCUS_STATUS_INVALID_SCENARIO, "{msg}");
    let mut sim = ptr::null_mut();
    let missing = tmp("no-such-dir/none.ckpt");
    // SAFETY: NUL-terminated paths, writable out.
    unsafe {
        let s = meniscus_sim_load_checkpoint(missing.as_ptr(), &mut sim);
        assert_eq!(s, MENISCUS_STATUS_IO_ERROR);
        let junk = tmp("junk.ckpt");
        std::fs::write(junk.to_str().unwrap(), b"not a checkpoint at all").unwrap();
        let s = meniscus_sim_load_checkpoint(junk.as_ptr(), &mut sim);
        assert_eq!(
            s,
            MENISCUS_STATUS_INVALID_CHECKPOINT,
            "{}",
            last_error(ptr::null())
        );
    }
    assert!(sim.is_null());
}

fn ids(sim: *const meniscus_sim) -> Vec<u32> {
    // SAFETY: live handle, a buffer of the reported size.
    unsafe {
        let mut n = 0;
        assert_eq!(meniscus_sim_len(sim, &mut n), MENISCUS_STATUS_OK);
        let mut out = vec![0u32; n];
        assert_eq!(
            meniscus_sim_ids(sim, out.as_mut_ptr(), n),
            MENISCUS_STATUS_OK
        );
        out
    }
}

fn positions(sim: *const meniscus_sim) -> Vec<[f64; 3]> {
    // SAFETY: live handle, a buffer of the reported size.
    unsafe {
        let mut n = 0;
        assert_eq!(meniscus_sim_len(sim, &mut n), MENISCUS_STATUS_OK);
        let mut out = vec![0.0; 3 * n];
        let s = meniscus_sim_positions(sim, out.as_mut_ptr(), out.len());
        assert_eq!(s, MENISCUS_STATUS_OK);
        out.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
    }
}

#[test]
fn ids_and_the_next_id_survive_a_checkpoint() {
    let a = quickstart();
    // Remove every third particle, so ids are no longer 0..n, then let the cell sort move
    // the rest.
    let n = ids(a).len();
    let keep: Vec<u8> = (0..n).map(|i| u8::from(i % 3 != 0)).collect();
    // SAFETY: live handle, `keep` of the particle count.
    let s = unsafe { meniscus_sim_remove_particles(a, keep.as_ptr(), n, ptr::null_mut()) };
    assert_eq!(s, MENISCUS_STATUS_OK);
    step(a, 3);
    let before = ids(a);
    assert!(before.iter().any(|&id| id as usize >= before.len()));
    let path = tmp("ffi-ids.ckpt");
    let again = tmp("ffi-ids-again.ckpt");
    // SAFETY: live handles, NUL-terminated paths, writable out.
    let b = unsafe {
        assert_eq!(
            meniscus_sim_save_checkpoint(a, path.as_ptr()),
            MENISCUS_STATUS_OK
        );
        let mut b = ptr::null_mut();
        assert_eq!(
            meniscus_sim_load_checkpoint(path.as_ptr(), &mut b),
            MENISCUS_STATUS_OK
        );
        assert_eq!(
            meniscus_sim_save_checkpoint(b, again.as_ptr()),
            MENISCUS_STATUS_OK
        );
        b
    };
    assert_eq!(
        ids(b),
        before,
        "the loaded particles keep their ids, in order"
    );
    // By id: each id's position is the one saved.
    let (pa, pb) = (positions(a), positions(b));
    for (k, id) in ids(b).iter().enumerate() {
        let i = ids(a).iter().position(|x| x == id).unwrap();
        assert_eq!(pa[i], pb[k], "id {id}");
    }
    // The next id too: the checkpoint of the loaded simulation carries the original's.
    let read = |p: &CString| {
        meniscus::run::checkpoint::Checkpoint::read(std::path::Path::new(p.to_str().unwrap()))
            .unwrap()
            .state
    };
    let (sa, sb) = (read(&path), read(&again));
    assert_eq!(sa.next_id as usize, n);
    assert_eq!((sb.id, sb.next_id), (sa.id, sa.next_id));
    step(a, 2);
    step(b, 2);
    assert_eq!(ids(a), ids(b));
    free(a);
    free(b);
}

/// drop-2d with pair lists of skin `skin` (a length).
fn drop_with_skin(skin: f64) -> String {
    let text = meniscus::scenario::builtin::text("drop-2d").unwrap();
    let with = text.replacen("range = 1.0 ", &format!("range = 1.0\nskin = {skin} "), 1);
    assert_ne!(with, text, "drop-2d sets its kernel range");
    with
}

/// The host's own simulation of `text`, as `meniscus run` instantiates it, after `steps`.
fn host_bits(text: &str, steps: u64) -> (u64, Vec<u64>) {
    let scenario = meniscus::Scenario::from_toml(text).unwrap();
    let mut state = scenario.validate().unwrap().initial_state().unwrap();
    state.skin = scenario.kernel.skin;
    let mut store = state.storage(0).unwrap();
    let mut sim = state.instantiate(&mut store).unwrap();
    assert_eq!(sim.pair_list_skin(), scenario.kernel.skin);
    for _ in 0..steps {
        sim.step().unwrap();
    }
    let bits = sim
        .positions()
        .iter()
        .chain(sim.velocities())
        .flat_map(|p| [p.x, p.y, p.z])
        .map(f64::to_bits)
        .collect();
    (sim.steps(), bits)
}

#[test]
fn a_checkpoint_with_pair_lists_resumes_bit_for_bit_from_c() {
    let text = drop_with_skin(0.3);
    let whole = from_scenario(&text).unwrap();
    step(whole, 12);
    // The C handle keeps the lists the host keeps: the same bits as the host's run, which
    // differ from a run without lists in the last bits.
    let with_lists = host_bits(&text, 12);
    assert_eq!(state_bits(whole), with_lists);
    assert_ne!(state_bits(whole), host_bits(&drop_with_skin(0.0), 12));
    for stop in [1, 5, 9] {
        let a = from_scenario(&text).unwrap();
        step(a, stop);
        let path = tmp(&format!("ffi-lists-{stop}.ckpt"));
        // SAFETY: live handle, NUL-terminated path, writable out.
        let b = unsafe {
            assert_eq!(
                meniscus_sim_save_checkpoint(a, path.as_ptr()),
                MENISCUS_STATUS_OK
            );
            let mut b = ptr::null_mut();
            assert_eq!(
                meniscus_sim_load_checkpoint(path.as_ptr(), &mut b),
                MENISCUS_STATUS_OK,
                "{}",
                last_error(ptr::null())
            );
            b
        };
        step(b, 12 - stop);
        assert_eq!(state_bits(b), state_bits(whole), "stopped at step {stop}");
        free(a);
        free(b);
    }
    free(whole);
}
