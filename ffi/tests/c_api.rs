//! Tests through C: the committed header against Cargo.toml and a
//! fresh cbindgen run, the header as C99 and C++, and the C programs of `examples/c/` and
//! `ffi/tests/c/` compiled against it, linked to the staticlib and run (and once under
//! valgrind memcheck when valgrind is installed). A missing cbindgen or valgrind skips its
//! test with a note, or fails it when the environment variable `CI` is set.
//!
//! The staticlib is built by this test with the same cargo, profile and features as the test
//! itself (`cargo build -p meniscus-ffi --profile <this one>`), which reuses the library cargo
//! just compiled for the test, so it works in a clean clone and is never stale.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The pinned cbindgen that generates `include/meniscus.h`.
const CBINDGEN_VERSION: &str = "0.29.2";

/// What the staticlib needs from the system (`--print native-static-libs` on Linux).
const NATIVE_LIBS: &[&str] = &[
    "-lgcc_s",
    "-lutil",
    "-lrt",
    "-lpthread",
    "-lm",
    "-ldl",
    "-lc",
];

fn workspace() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

fn header() -> PathBuf {
    workspace().join("include/meniscus.h")
}

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("meniscus-c");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn check(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Builds the staticlib once, with this test's own profile, and returns its path.
fn staticlib() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| {
        // This test runs from <target>/<profile dir>/deps/.
        let exe = std::env::current_exe().unwrap();
        let profile_dir = exe.parent().unwrap().parent().unwrap();
        let profile = match profile_dir.file_name().unwrap().to_str().unwrap() {
            "debug" => "test",
            other => other,
        };
        let mut cmd = Command::new(env!("CARGO"));
        cmd.current_dir(workspace())
            .args(["build", "-p", "meniscus-ffi", "--message-format=json"])
            .args(["--profile", profile]);
        if !cfg!(feature = "host") {
            cmd.arg("--no-default-features");
        }
        let out = cmd.output().unwrap();
        check("cargo build -p meniscus-ffi", &out);
        let json = String::from_utf8(out.stdout).unwrap();
        let lib = json
            .lines()
            .filter(|l| l.contains("compiler-artifact") && l.contains("\"meniscus_ffi\""))
            .flat_map(|l| l.split('"'))
            .find(|s| s.ends_with("libmeniscus_ffi.a"))
            .expect("cargo reported no libmeniscus_ffi.a");
        PathBuf::from(lib)
    })
}

fn compiler(cpp: bool) -> String {
    let (var, default) = if cpp { ("CXX", "c++") } else { ("CC", "cc") };
    std::env::var(var).unwrap_or_else(|_| default.to_string())
}

/// The flags C sources are compiled with: strict C99, and C++ compatibility (`-Wc++-compat`:
/// the header must not use a name as both a typedef and a tag, for one).
const C_FLAGS: &[&str] = &[
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wc++-compat",
    "-Werror",
    "-pedantic",
];

/// Compiles `source` against the header and links it to the staticlib.
fn build(source: &Path, name: &str) -> PathBuf {
    let cpp = source.extension().is_some_and(|e| e == "cpp");
    let exe = out_dir().join(name);
    let mut cmd = Command::new(compiler(cpp));
    if cpp {
        cmd.args(["-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic"]);
    } else {
        cmd.args(C_FLAGS);
    }
    cmd.args(["-O2", "-g", "-I"])
        .arg(workspace().join("include"))
        .arg(source)
        .arg(staticlib())
        .args(NATIVE_LIBS)
        .arg("-o")
        .arg(&exe);
    check(
        &format!("compiling {}", source.display()),
        &cmd.output().unwrap(),
    );
    exe
}

fn run(exe: &Path, args: &[&str]) -> String {
    let out = Command::new(exe).args(args).output().unwrap();
    check(&exe.display().to_string(), &out);
    String::from_utf8(out.stdout).unwrap()
}

/// One report line of drop.c / embedded.c.
#[derive(Debug, PartialEq)]
struct Report {
    step: u64,
    time: f64,
    radius: f64,
    mass: f64,
    particles: usize,
    kinetic: f64,
}

fn reports(stdout: &str) -> Vec<Report> {
    stdout
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(f.len(), 6, "bad line {l:?}");
            Report {
                step: f[0].parse().unwrap(),
                time: f[1].parse().unwrap(),
                radius: f[2].parse().unwrap(),
                mass: f[3].parse().unwrap(),
                particles: f[4].parse().unwrap(),
                kinetic: f[5].parse().unwrap(),
            }
        })
        .collect()
}

/// The drop keeps its particles and mass, stays round and near its initial radius 2, and
/// the run reaches its last step.
fn check_drop(stdout: &str, steps: u64) {
    let r = reports(stdout);
    assert!(r.len() >= 2, "{stdout}");
    let first = &r[0];
    assert_eq!(first.step, 0);
    assert!((first.radius - 2.0).abs() < 0.05, "{stdout}");
    for line in &r {
        assert_eq!(
            line.particles, first.particles,
            "particle count changed:\n{stdout}"
        );
        assert_eq!(line.mass, first.mass, "mass changed:\n{stdout}");
        assert!(
            (1.8..2.1).contains(&line.radius),
            "radius out of bounds:\n{stdout}"
        );
        assert!(line.kinetic.is_finite() && line.time >= 0.0, "{stdout}");
    }
    assert_eq!(r.last().unwrap().step, steps, "{stdout}");
}

fn cargo_toml_version() -> String {
    // The workspace's version (ffi inherits it with `version.workspace = true`).
    let toml = std::fs::read_to_string(workspace().join("Cargo.toml")).unwrap();
    let package = toml.split("[workspace.package]").nth(1).unwrap();
    let line = package
        .lines()
        .find(|l| l.trim_start().starts_with("version"))
        .unwrap();
    line.split('"').nth(1).unwrap().to_string()
}

fn header_define(text: &str, name: &str) -> String {
    let prefix = format!("#define {name} ");
    text.lines()
        .find_map(|l| l.strip_prefix(&prefix))
        .unwrap_or_else(|| panic!("{name} not in the header"))
        .trim()
        .to_string()
}

#[test]
fn version_macros_match_cargo_toml() {
    let version = cargo_toml_version();
    assert_eq!(version, env!("CARGO_PKG_VERSION"));
    let text = std::fs::read_to_string(header()).unwrap();
    let parts: Vec<&str> = version.split('.').collect();
    assert_eq!(header_define(&text, "MENISCUS_VERSION_MAJOR"), parts[0]);
    assert_eq!(header_define(&text, "MENISCUS_VERSION_MINOR"), parts[1]);
    assert_eq!(header_define(&text, "MENISCUS_VERSION_PATCH"), parts[2]);
    let lib = unsafe { std::ffi::CStr::from_ptr(meniscus_ffi::meniscus_version()) };
    assert_eq!(lib.to_str().unwrap(), version);
    let n: Vec<u32> = parts.iter().map(|p| p.parse().unwrap()).collect();
    assert_eq!(
        meniscus_ffi::meniscus_version_number(),
        n[0] * 1_000_000 + n[1] * 1000 + n[2]
    );
}

/// Whether this is a CI run: the environment variable `CI` is set (to anything but empty,
/// `0` or `false`; `.ci/run` exports `CI=1`).
fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !matches!(v.trim(), "" | "0" | "false"))
}

/// A check that cannot run because `why`: a failure in CI, where every tool must be there,
/// and a skip with a note on standard error elsewhere.
fn cannot_run(check: &str, why: &str) {
    assert!(
        !in_ci(),
        "{check}: {why}, and CI is set: in CI this check must run (install the tool)"
    );
    eprintln!("note: {check} skipped: {why} (with CI=1 this is a failure)");
}

/// The committed header equals a fresh generation (skipped, with a note, when the pinned
/// cbindgen is not installed, and failed then under `CI`; `.ci/run` installs it and diffs
/// as well).
#[test]
fn committed_header_is_current() {
    let what = "header freshness";
    let Ok(out) = Command::new("cbindgen").arg("--version").output() else {
        return cannot_run(what, "cbindgen is not installed");
    };
    let v = String::from_utf8_lossy(&out.stdout);
    if !v.contains(CBINDGEN_VERSION) {
        let why = format!("cbindgen is {}, not {CBINDGEN_VERSION}", v.trim());
        return cannot_run(what, &why);
    }
    let fresh = out_dir().join("meniscus.h");
    let out = Command::new("cbindgen")
        .current_dir(workspace())
        .args([
            "--config",
            "ffi/cbindgen.toml",
            "--crate",
            "meniscus-ffi",
            "--quiet",
        ])
        .arg("--output")
        .arg(&fresh)
        .arg("ffi")
        .output()
        .unwrap();
    check("cbindgen", &out);
    let committed = std::fs::read_to_string(header()).unwrap();
    assert!(
        committed == std::fs::read_to_string(&fresh).unwrap(),
        "include/meniscus.h is stale: regenerate it with cbindgen {CBINDGEN_VERSION} \
         (see ffi/cbindgen.toml)"
    );
}

#[test]
fn header_compiles_as_strict_c99_with_cpp_compat_and_as_cpp_included_twice() {
    // Plain ASCII: no compiler or code page can misread it.
    assert!(std::fs::read_to_string(header()).unwrap().is_ascii());
    let src = out_dir().join("twice.c");
    std::fs::write(
        &src,
        "#include \"meniscus.h\"\n#include \"meniscus.h\"\n\
         int main(void) { return meniscus_version_number() == MENISCUS_VERSION_NUMBER ? 0 : 1; }\n",
    )
    .unwrap();
    let include = workspace().join("include");
    for (cc, flags) in [
        (compiler(false), C_FLAGS),
        (
            compiler(true),
            &["-x", "c++", "-Wall", "-Wextra", "-Werror", "-pedantic"][..],
        ),
    ] {
        let out = Command::new(&cc)
            .args(flags)
            .arg("-fsyntax-only")
            .arg("-I")
            .arg(&include)
            .arg(&src)
            .output()
            .unwrap();
        check(&format!("{cc} {flags:?}"), &out);
    }
}

#[test]
fn c_programs_get_the_documented_statuses() {
    let exe = build(&workspace().join("ffi/tests/c/errors.c"), "errors");
    let dir = out_dir();
    assert!(run(&exe, &[dir.to_str().unwrap()]).contains("all checks passed"));
}

#[test]
fn c_program_sets_reflecting_surfaces() {
    let exe = build(&workspace().join("ffi/tests/c/surfaces.c"), "surfaces");
    assert!(run(&exe, &[]).contains("surfaces ok"));
}

#[test]
fn cpp_program_links_and_runs() {
    let exe = build(&workspace().join("ffi/tests/c/header.cpp"), "header_cpp");
    assert!(run(&exe, &[]).contains("c++ ok"));
}

#[test]
fn drop_example_relaxes_and_conserves_particles() {
    let exe = build(&workspace().join("examples/c/drop.c"), "drop");
    check_drop(&run(&exe, &["600"]), 600);
}

#[test]
fn embedded_example_matches_the_heap_example() {
    let drop = build(&workspace().join("examples/c/drop.c"), "drop_for_embedded");
    let embedded = build(&workspace().join("examples/c/embedded.c"), "embedded");
    let (a, b) = (run(&drop, &["150"]), run(&embedded, &["150"]));
    check_drop(&b, 150);
    // Same physics, same bits: only the comment lines differ.
    assert_eq!(reports(&a), reports(&b));
}

fn valgrind() -> bool {
    Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn memcheck(exe: &Path, args: &[&str]) -> String {
    let out = Command::new("valgrind")
        .args([
            "--tool=memcheck",
            "--error-exitcode=99",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite,indirect",
        ])
        .arg(exe)
        .args(args)
        .output()
        .unwrap();
    check(&format!("valgrind {}", exe.display()), &out);
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
#[ignore = "long: `cargo test --workspace -- --ignored`, which .ci/run runs"]
fn c_programs_are_clean_under_valgrind() {
    if !valgrind() {
        return cannot_run(
            "valgrind memcheck of the C programs",
            "valgrind is not installed",
        );
    }
    let drop = build(&workspace().join("examples/c/drop.c"), "drop_for_valgrind");
    let embedded = build(
        &workspace().join("examples/c/embedded.c"),
        "embedded_for_valgrind",
    );
    let errors = build(
        &workspace().join("ffi/tests/c/errors.c"),
        "errors_for_valgrind",
    );
    let log = memcheck(&drop, &["15"]);
    assert!(log.contains("ERROR SUMMARY: 0 errors"), "{log}");
    assert!(log.contains("All heap blocks were freed"), "{log}");
    // The caller-memory path allocates nothing at all, neither in C nor in Rust.
    let log = memcheck(&embedded, &["15"]);
    assert!(log.contains("total heap usage: 0 allocs"), "{log}");
    let dir = out_dir().join("valgrind");
    std::fs::create_dir_all(&dir).unwrap();
    let log = memcheck(&errors, &[dir.to_str().unwrap()]);
    assert!(log.contains("ERROR SUMMARY: 0 errors"), "{log}");
}
