//! Ctrl-C (SIGINT) stops a run after the current step with a checkpoint that resumes, and
//! exits 130 with the resume command.

mod common;

use meniscus::run::checkpoint::Checkpoint;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn sigint_writes_a_checkpoint_and_stops() {
    let dir = common::temp_dir("ctrlc");
    let scenario = dir.join("long.toml");
    // Long enough that it is still running when the signal comes.
    std::fs::write(
        &scenario,
        common::SMALL_3D.replace("steps = 30", "steps = 1000000"),
    )
    .unwrap();
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_meniscus"))
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&out)
        .args(["--threads", "1", "--plain"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first snapshot: by then the handler is installed and the loop is running.
    let started = Instant::now();
    while !out.join("small3d.pvd").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the run did not stop"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let output = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    // Stopped early: not a success, but the shell's code for SIGINT, and the way on.
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stdout.contains("stopped early"), "{stdout}");
    assert!(stderr.contains("writing a checkpoint"), "{stderr}");
    let resume = format!(
        "meniscus run --resume {}",
        out.join("checkpoint.bin").display()
    );
    assert!(stderr.contains(&resume), "{stderr}");
    let ck = Checkpoint::read(&out.join("checkpoint.bin")).unwrap();
    assert!(ck.state.steps > 0 && ck.state.steps < 1_000_000);
}
