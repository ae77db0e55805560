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
        .args(["--set", "phases.relax.steps=1000000"])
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
        "phases.relax.steps=10",
        "--set",
        "phases.invade.steps=20",
    ];
    for extra in [&["--force"][..], &[][..]] {
        let mut args = vec!["run", "quickstart", "--out", "x", "--plain"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&small);
        let b = run(&args, &dir);
        assert_eq!(b.status.code(), Some(1), "{}", stderr(&b));
        assert!(
            stderr(&b).contains("still writing into it"),
            "{}",
            stderr(&b)
        );
    }
    // A resume of A's own checkpoint is refused too.
    let b = run(&["run", "--resume", "x/checkpoint.bin", "--plain"], &dir);
    assert_eq!(b.status.code(), Some(1), "{}", stderr(&b));
    assert!(
        stderr(&b).contains("still writing into it"),
        "{}",
        stderr(&b)
    );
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
    assert!(
        !e.contains("panicked") && !e.contains("memory allocation"),
        "{e}"
    );
}

/// The bench's skin is a length (`--skin-length`); the old `--skin`, in units of h, is refused
/// with its conversion rather than read in the new unit.
#[test]
fn bench_skin_is_a_length_and_the_old_flag_is_refused() {
    let dir = common::temp_dir("hostile-bench-skin");
    let small = ["bench", "--dim", "2", "--particles", "1000", "--steps", "1"];
    let o = run(&[&small[..], &["--skin", "0.3"]].concat(), &dir);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("--skin is gone") && e.contains("--skin-length 0.1"),
        "{e}"
    );
    let o = run(&[&small[..], &["--skin-length", "1.5"]].concat(), &dir);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("--skin-length 1.5 is out of range"), "{e}");
    let o = run(
        &[&small[..], &["--skin-length", "0.2", "--json"]].concat(),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["skin_length"], 0.2, "{json}");
    assert!(json.get("skin").is_none(), "{json}");
}

#[test]
fn a_particle_scenario_past_the_machine_is_refused_by_check_and_run() {
    let dir = common::temp_dir("hostile-particles");
    for cmd in [
        &["check", "drop-2d"][..],
        &["run", "drop-2d", "--out", "o"][..],
    ] {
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

const ASC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../examples/fractures/aperture.asc"
);
const FRACTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/fractures");

fn fracture(dir: &Path, args: &[&str]) -> Output {
    exe()
        .current_dir(dir)
        .arg("fracture")
        .args(args)
        .output()
        .unwrap()
}

/// Refused with exit 1 (not a panic, not an abort), a message holding every one of
/// `needles`, and no output folder.
fn refused(dir: &Path, args: &[&str], needles: &[&str]) {
    let o = fracture(dir, &[args, &["--out", "refused"]].concat());
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
    for n in needles {
        assert!(e.contains(n), "{args:?}: `{n}` not in {e}");
    }
    assert!(!dir.join("refused").exists(), "{args:?} wrote output");
}

#[test]
fn a_huge_cellsize_or_unit_is_refused_before_allocating() {
    let dir = common::temp_dir("hostile-asc-size");
    let text = std::fs::read_to_string(ASC).unwrap();
    for cellsize in ["1e300", "1e10", "1e6", "500"] {
        let f = dir.join(format!("c{cellsize}.asc"));
        std::fs::write(
            &f,
            text.replace("cellsize 0.05", &format!("cellsize {cellsize}")),
        )
        .unwrap();
        refused(
            &dir,
            &["--from", f.to_str().unwrap()],
            &["measured.unit", "past 1000 a side", "GiB"],
        );
    }
    for unit in ["1e-300", "1e-6"] {
        refused(
            &dir,
            &["--from", ASC, "--unit", unit],
            &["measured.unit", "past 1000 a side"],
        );
    }
    // The same map in a scenario file is refused by `check` the same way.
    let scenario = std::fs::read_to_string(format!("{FRACTURES}/measured-invasion.toml"))
        .unwrap()
        .replace("aperture.asc", &format!("{FRACTURES}/aperture.asc"));
    let f = dir.join("s.toml");
    std::fs::write(&f, scenario).unwrap();
    let o = run(
        &[
            "check",
            f.to_str().unwrap(),
            "--set",
            "invasion.fracture.measured.unit=1e-300",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("measured.unit"), "{}", stderr(&o));
}

#[test]
fn broken_esri_headers_and_absurd_values_are_named() {
    let dir = common::temp_dir("hostile-asc-header");
    let text = std::fs::read_to_string(ASC).unwrap();
    let cases = [
        (text.replace("cellsize 0.05\n", ""), "no `cellsize`"),
        (format!("ncols 40\n{text}"), "`ncols` is given twice"),
        (
            text.replace("ncols 40", "ncols 1e30"),
            "`ncols` is 1000000000000000000000000000000",
        ),
        (text.replace("nrows 6", "nrows 6.5"), "`nrows` is 6.5"),
        (
            text.replace("cellsize 0.05", "cellsize -1"),
            "`cellsize` is -1",
        ),
    ];
    for (k, (t, needle)) in cases.iter().enumerate() {
        let f = dir.join(format!("h{k}.asc"));
        std::fs::write(&f, t).unwrap();
        refused(&dir, &["--from", f.to_str().unwrap()], &[needle]);
    }
    // 1e308 is a number, but no height: refused rather than turned into a closed fracture.
    let f = dir.join("huge.csv");
    std::fs::write(&f, "1e308,1e308,1e308\n1e308,1e308,1e308\n").unwrap();
    refused(
        &dir,
        &[
            "--from",
            f.to_str().unwrap(),
            "--spacing",
            "0.05",
            "--unit",
            "0.1",
        ],
        &["row 0, column 0", "1e308"],
    );
}

#[test]
fn a_closed_map_or_swapped_walls_are_refused_and_crossing_walls_warned() {
    let dir = common::temp_dir("hostile-closed");
    for (name, v) in [("zero.csv", "0"), ("negative.csv", "-0.5")] {
        let f = dir.join(name);
        std::fs::write(&f, format!("{v},{v},{v}\n{v},{v},{v}\n")).unwrap();
        refused(
            &dir,
            &["--from", f.to_str().unwrap(), "--spacing", "0.5"],
            &["measured.aperture", "zero or negative everywhere"],
        );
    }
    let (lo, up) = (
        format!("{FRACTURES}/lower.csv"),
        format!("{FRACTURES}/upper.csv"),
    );
    refused(
        &dir,
        &[
            "--lower",
            &up,
            "--upper",
            &lo,
            "--spacing",
            "0.05",
            "--unit",
            "0.1",
        ],
        &["measured.upper", "swapped"],
    );
    // Crossing over part of the map: taken as contact, with a warning.
    let f = dir.join("flat.csv");
    let lower = std::fs::read_to_string(&lo).unwrap();
    let rows: Vec<&str> = lower.lines().filter(|l| !l.starts_with('#')).collect();
    let width = rows[0].split(',').count();
    let flat: Vec<String> = rows.iter().map(|_| vec!["0.1"; width].join(",")).collect();
    std::fs::write(&f, flat.join("\n")).unwrap();
    let o = fracture(
        &dir,
        &[
            "--lower",
            &lo,
            "--upper",
            f.to_str().unwrap(),
            "--spacing",
            "0.05",
            "--unit",
            "0.1",
            "--out",
            "cross",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("below the lower one over"),
        "{}",
        stderr(&o)
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains("H = "));
}

#[test]
fn a_shift_that_is_a_multiple_of_the_footprint_is_refused() {
    let dir = common::temp_dir("hostile-shift");
    refused(
        &dir,
        &["--size", "4", "4"],
        &["shift = [8, 4]", "whole multiple"],
    );
    let o = fracture(
        &dir,
        &["--size", "4", "4", "--shift", "1", "2", "--out", "ok"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn fracture_does_not_overwrite_a_folder_of_the_users_files() {
    let dir = common::temp_dir("hostile-fracture-out");
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("aperture.csv"), "my data").unwrap();
    let o = fracture(&dir, &["--out", "mine"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("aperture.csv would be replaced"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(mine.join("aperture.csv")).unwrap(),
        "my data"
    );
    // Its own folder it writes over; --force writes into the user's.
    for args in [
        &["--out", "own"][..],
        &["--out", "own"][..],
        &["--out", "mine", "--force"][..],
    ] {
        let o = fracture(&dir, args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    assert_ne!(
        std::fs::read_to_string(mine.join("aperture.csv")).unwrap(),
        "my data"
    );
}

/// A quickstart stopped a few steps into the invasion, in `dir/ck`: its checkpoint.
fn stopped_invasion(dir: &Path) -> std::path::PathBuf {
    use meniscus::run::progress::ProgressMode;
    use meniscus::run::{RunOptions, Start};
    use std::sync::atomic::AtomicBool;
    static NO_STOP: AtomicBool = AtomicBool::new(false);
    let text = meniscus::scenario::builtin::text("quickstart").unwrap();
    let text = meniscus::scenario::with_overrides(
        text,
        &[
            "phases.relax.steps=10".into(),
            "phases.invade.steps=40".into(),
        ],
    )
    .unwrap();
    let s = meniscus::scenario::ScenarioFile::from_toml(&text).unwrap();
    let out = dir.join("ck");
    let r = meniscus::run::run(
        Start::fresh(s).unwrap(),
        &RunOptions {
            out_dir: out.clone(),
            threads: 1,
            progress: ProgressMode::Quiet,
            stop: &NO_STOP,
            stop_at: Some((1, 5)),
            force: false,
        },
    )
    .unwrap();
    assert!(r.interrupted);
    out.join("checkpoint.bin")
}

/// Runs `args` in `dir`, killed after `limit`: `None` if it was still running then.
fn run_within(args: &[&str], dir: &Path, limit: Duration) -> Option<Output> {
    let mut child = exe()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Some(child.wait_with_output().unwrap())
}

#[test]
fn a_checkpoint_with_edited_counts_is_refused_before_allocating_or_stepping() {
    use meniscus::run::checkpoint::Checkpoint;
    let dir = common::temp_dir("hostile-counts");
    let path = stopped_invasion(&dir);
    let ck = Checkpoint::read(&path).unwrap();
    // The invasion's named state: the set-up's counts (the pool to keep, the boundary
    // particles) among its pieces.
    use meniscus::experiment::state;
    let entries = state::read(&ck.protocol).expect("named state").unwrap();
    for (counter, value, needle) in [
        ("pool", 1u64 << 40, "a pool of"),
        ("boundary", 1u64 << 40, "boundary particles"),
        ("pool", 50_000, "a pool of"),
    ] {
        let mut edited = ck.clone();
        let mut e = entries.clone();
        let setup = e.iter_mut().find(|x| x.name == "setup").unwrap();
        setup.state[counter] = serde_json::json!(value);
        edited.protocol = state::write(&e);
        let f = dir.join(format!("edited-{counter}-{value}.bin"));
        edited.write(&f).unwrap();
        let out = format!("resumed-{counter}-{value}");
        let o = run_within(
            &[
                "run",
                "--resume",
                f.to_str().unwrap(),
                "--out",
                &out,
                "--plain",
            ],
            &dir,
            Duration::from_secs(60),
        )
        .unwrap_or_else(|| panic!("counter {counter} = {value}: the resume hung"));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "counter {counter} = {value}: {e}");
        assert!(e.contains("malformed content") && e.contains(needle), "{e}");
        assert!(!e.contains("memory allocation"), "{e}");
    }
    // The unedited checkpoint still resumes.
    let o = run(
        &["run", "--resume", path.to_str().unwrap(), "--plain"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

fn drop_2d() -> String {
    meniscus::scenario::builtin::text("drop-2d")
        .unwrap()
        .to_string()
}

fn check_text(dir: &Path, name: &str, text: &str, sets: &[&str]) -> Output {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    let mut args = vec!["check", f.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    run(&args, dir)
}

#[test]
fn an_override_with_a_line_break_is_refused() {
    let dir = common::temp_dir("hostile-set-newline");
    let o = run(
        &["check", "quickstart", "--set", "invasion.g=0.03\ndt=0.5"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("line break"), "{}", stderr(&o));
}

#[test]
fn an_override_that_dots_into_a_list_says_how_to_index_it() {
    let dir = common::temp_dir("hostile-set-list");
    let o = run(
        &["check", "permeability-slit", "--set", "phases.1.steps=10"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("`phases[1]`"), "{}", stderr(&o));
    let o = run(
        &["check", "permeability-slit", "--set", "phases[1].steps=10"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // ... or by its name, and a wrong name lists the names there are.
    let o = run(
        &[
            "check",
            "permeability-slit",
            "--set",
            "phases.flow.steps=10",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(
        &["check", "permeability-slit", "--set", "phases.flo.steps=10"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no entry named `flo`") && stderr(&o).contains("`relax`, `flow`"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_interaction_between_three_kinds_is_refused() {
    let dir = common::temp_dir("hostile-between");
    let text = drop_2d().replace(
        "between = [\"liquid\", \"liquid\"]",
        "between = [\"liquid\", \"liquid\", \"liquid\"]",
    );
    assert!(text.contains("\"liquid\", \"liquid\", \"liquid\""));
    let o = check_text(&dir, "three.toml", &text, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("names 3 kinds"), "{}", stderr(&o));
}

#[test]
fn the_resume_command_is_quoted_for_the_shell() {
    use meniscus::run::manifest::resume_command;
    assert_eq!(
        resume_command(Path::new("out/q/checkpoint.bin")),
        "meniscus run --resume out/q/checkpoint.bin"
    );
    assert_eq!(
        resume_command(Path::new("my runs/it's/checkpoint.bin")),
        "meniscus run --resume 'my runs/it'\\''s/checkpoint.bin'"
    );
    // Through a real shell: the quoted path reaches the program as one argument.
    let path = "my runs/it's $HOME/checkpoint.bin";
    let cmd = resume_command(Path::new(path)).replace("meniscus run --resume ", "printf %s ");
    let o = Command::new("sh").args(["-c", &cmd]).output().unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), path);
}

#[test]
fn a_run_killed_before_its_first_checkpoint_is_not_offered_for_resume() {
    let dir = common::temp_dir("hostile-killed-early");
    let out = dir.join("k");
    // What a run killed 10 ms in leaves: its manifest and a first diagnostics row.
    let mut a = long_run(&out);
    wait_for(&out.join("manifest.toml"), "the run did not start");
    a.kill().unwrap();
    a.wait().unwrap();
    let _ = std::fs::remove_file(out.join("checkpoint.bin"));
    std::fs::write(out.join("diagnostics.csv"), "step\n").unwrap();
    let o = run(&["run", "quickstart", "--out", "k"], &dir);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("before writing a checkpoint") && e.contains("--force"),
        "{e}"
    );
    assert!(!e.contains("--resume"), "{e}");
    // A missing checkpoint's reason is said once.
    let o = run(&["run", "--resume", "k/checkpoint.bin"], &dir);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
}

#[test]
fn a_folder_of_the_users_files_is_not_called_another_run() {
    let dir = common::temp_dir("hostile-user-folder");
    std::fs::create_dir_all(dir.join("thesis")).unwrap();
    std::fs::write(dir.join("thesis/chapter.tex"), "x").unwrap();
    let o = run(&["run", "quickstart", "--out", "thesis"], &dir);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("not a meniscus run's"), "{e}");
    assert!(!e.contains("--resume") && !e.contains("another run"), "{e}");
    // The refusal leaves the folder as it was.
    let names: Vec<_> = std::fs::read_dir(dir.join("thesis")).unwrap().collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn resuming_a_finished_run_says_so_and_a_new_folder_warns_of_a_partial_history() {
    let dir = common::temp_dir("hostile-finished");
    let o = run(
        &[
            "run",
            "quickstart",
            "--out",
            "done",
            "--plain",
            "--set",
            "phases.relax.steps=10",
            "--set",
            "phases.invade.steps=20",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // What a killed atomic write leaves behind goes with the resume.
    std::fs::write(dir.join("done/aperture.png.tmp"), "partial").unwrap();
    let o = run(&["run", "--resume", "done/checkpoint.bin", "--plain"], &dir);
    assert!(!dir.join("done/aperture.png.tmp").exists());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.contains("had already ended"), "{out}");
    assert!(!out.contains("still relaxing"), "{out}");
    // Copied elsewhere and resumed into a new folder: warned.
    let ck = stopped_invasion(&dir);
    std::fs::copy(&ck, dir.join("copy.bin")).unwrap();
    let o = run(
        &[
            "run",
            "--resume",
            "copy.bin",
            "--out",
            "elsewhere",
            "--plain",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("the history there is partial"),
        "{}",
        stderr(&o)
    );
    // Its collection lists only the snapshots that are in that folder.
    let pvd = std::fs::read_to_string(dir.join("elsewhere/quickstart.pvd")).unwrap();
    for name in pvd.split("file=\"").skip(1) {
        let name = name.split('"').next().unwrap();
        assert!(
            dir.join("elsewhere").join(name).is_file(),
            "{name} listed: {pvd}"
        );
    }
    // Into its own folder: no warning.
    let o = run(&["run", "--resume", ck.to_str().unwrap(), "--plain"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("partial"), "{}", stderr(&o));
}

#[test]
fn errors_name_the_key_that_is_wrong_and_say_it_once() {
    let dir = common::temp_dir("hostile-keys");
    let text = drop_2d().replace("range = 1.0", "range = -1.0");
    let o = check_text(&dir, "range.toml", &text, &[]);
    assert!(stderr(&o).contains("`kernel.range` = -1"), "{}", stderr(&o));
    let o = run(
        &["check", "quickstart", "--set", "invasion.fracture.lx=0"],
        &dir,
    );
    assert!(
        stderr(&o).contains("`invasion.fracture.lx` = 0"),
        "{}",
        stderr(&o)
    );
    for args in [
        &[
            "run",
            "quickstart",
            "--out",
            "dt",
            "--set",
            "invasion.dt=0.5",
        ][..],
        &["invade", "--g", "nan", "--out", "g"][..],
    ] {
        let o = run(args, &dir);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        let key = if args.contains(&"nan") {
            "`invasion.g` = NaN"
        } else {
            "`invasion.dt` = 0.5"
        };
        assert_eq!(e.matches(key).count(), 1, "{args:?}: {e}");
    }
}

#[test]
fn walls_that_exclude_every_particle_or_a_fill_past_the_eos_pole_fail_check() {
    let dir = common::temp_dir("hostile-walls");
    let walled = format!(
        "{}\n[[walls]]\ntype = \"plane\"\npoint = [0.0, 10.0]\nnormal = [0.0, 1.0]\n",
        drop_2d()
    );
    let o = check_text(&dir, "walled.toml", &walled, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`walls[0]`") && stderr(&o).contains("flip `normal`"),
        "{}",
        stderr(&o)
    );
    let o = check_text(&dir, "pole.toml", &drop_2d(), &["eos.covolume=1.0"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`eos.covolume` = 1") && stderr(&o).contains("pole"),
        "{}",
        stderr(&o)
    );
    // The shipped scenario passes.
    let o = check_text(&dir, "ok.toml", &drop_2d(), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_failed_write_says_why() {
    let reason = std::io::Error::from(std::io::ErrorKind::StorageFull).to_string();
    let e = meniscus::HostError::Output {
        path: "out/snapshot_001600.vtu".into(),
        source: std::io::Error::from(std::io::ErrorKind::StorageFull),
    };
    let interrupted = meniscus::HostError::Interrupted {
        error: Box::new(e),
        checkpoint: None,
    };
    let text = interrupted.to_string();
    assert!(
        text.contains(&format!("snapshot_001600.vtu: {reason}")),
        "{text}"
    );
}
