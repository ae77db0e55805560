//! Hostile use: two runs into one folder, sizes read from files or options that would
//! allocate past the machine, edited checkpoints, and options that would quietly do the
//! wrong thing. Each is refused (or warned about) with the key or option named, never a
//! panic or an abort.

mod common;

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn exe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meniscus"))
}

fn run(args: &[&str], dir: &Path) -> Output {
    exe().current_dir(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn wait_for(path: &Path, what: &str) {
    let started = Instant::now();
    while !path.exists() {
        assert!(started.elapsed() < Duration::from_secs(60), "{what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn long_run(out: &Path) -> Child {
    exe()
        .arg("run")
        .arg("quickstart")
        .arg("--out")
        .arg(out)
        .args(["--threads", "1", "--plain"])
        .args(["--set", "invasion.relax_steps=1000000"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn a_live_run_holds_its_folder_against_force_and_a_killed_one_does_not() {
    let dir = common::temp_dir("hostile-lock");
    let out = dir.join("x");
    let mut a = long_run(&out);
    wait_for(&out.join("checkpoint.bin"), "run A did not start");
    let manifest = std::fs::read_to_string(out.join("manifest.toml")).unwrap();
    let small = [
        "--set",
        "invasion.relax_steps=10",
        "--set",
        "invasion.steps=20",
    ];
    for extra in [&["--force"][..], &[][..]] {
        let mut args = vec!["run", "quickstart", "--out", "x", "--plain"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&small);
        let b = run(&args, &dir);
        assert_eq!(b.status.code(), Some(1), "{}", stderr(&b));
        assert!(stderr(&b).contains("still writing into it"), "{}", stderr(&b));
    }
    // A resume of A's own checkpoint is refused too.
    let b = run(&["run", "--resume", "x/checkpoint.bin", "--plain"], &dir);
    assert_eq!(b.status.code(), Some(1), "{}", stderr(&b));
    assert!(stderr(&b).contains("still writing into it"), "{}", stderr(&b));
    // A is untouched and still running.
    assert!(a.try_wait().unwrap().is_none(), "run A ended");
    assert_eq!(
        std::fs::read_to_string(out.join("manifest.toml")).unwrap(),
        manifest
    );
    assert!(out.join("checkpoint.bin").is_file());
    // Killed with no chance to clean up: its lock goes with it.
    a.kill().unwrap();
    a.wait().unwrap();
    let mut args = vec!["run", "quickstart", "--out", "x", "--plain", "--force"];
    args.extend_from_slice(&small);
    let b = run(&args, &dir);
    assert!(b.status.success(), "{}", stderr(&b));
    assert_ne!(
        std::fs::read_to_string(out.join("manifest.toml")).unwrap(),
        manifest
    );
}

#[test]
fn bench_past_the_machine_is_refused_with_the_estimate_before_allocating() {
    let dir = common::temp_dir("hostile-bench");
    let o = exe()
        .current_dir(&dir)
        .env(meniscus::memory::LIMIT_VAR, (8u64 << 30).to_string())
        .args(["bench", "--particles", "50000000", "--neighbors", "600"])
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("--particles 50000000") && e.contains("GiB") && e.contains("8.0 GiB"),
        "{e}"
    );
    assert!(!e.contains("panicked") && !e.contains("memory allocation"), "{e}");
}

#[test]
fn a_particle_scenario_past_the_machine_is_refused_by_check_and_run() {
    let dir = common::temp_dir("hostile-particles");
    for cmd in [&["check", "drop-2d"][..], &["run", "drop-2d", "--out", "o"][..]] {
        let o = exe()
            .current_dir(&dir)
            .env(meniscus::memory::LIMIT_VAR, "100000")
            .args(cmd)
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{cmd:?}: {e}");
        assert!(
            e.contains("`particles`") && e.contains("GiB of memory available"),
            "{cmd:?}: {e}"
        );
    }
    assert!(!dir.join("o").exists(), "a refused run made its folder");
}
