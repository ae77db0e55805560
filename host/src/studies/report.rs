//! What a validation study hands back: named figures, checks against tolerances, the files it
//! wrote, and a verdict. Printed as text, or as one JSON object (`meniscus validate --json`).

use serde::Serialize;
use std::fmt;
use std::path::PathBuf;

/// One comparison against a tolerance.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What is compared.
    pub what: String,
    /// The measured figure.
    pub measured: f64,
    /// The bound it must meet.
    pub limit: f64,
    /// `"<="` or `">="`: how `measured` must relate to `limit`.
    pub relation: &'static str,
    /// Whether it does.
    pub passed: bool,
}

impl Check {
    /// `measured <= limit`.
    pub fn at_most(what: impl Into<String>, measured: f64, limit: f64) -> Self {
        Check {
            what: what.into(),
            measured,
            limit,
            relation: "<=",
            passed: measured <= limit,
        }
    }

    /// `measured >= limit`.
    pub fn at_least(what: impl Into<String>, measured: f64, limit: f64) -> Self {
        Check {
            what: what.into(),
            measured,
            limit,
            relation: ">=",
            passed: measured >= limit,
        }
    }

    /// A yes-or-no property (measured 1 or 0, limit 1).
    pub fn holds(what: impl Into<String>, ok: bool) -> Self {
        Check {
            what: what.into(),
            measured: if ok { 1.0 } else { 0.0 },
            limit: 1.0,
            relation: ">=",
            passed: ok,
        }
    }
}

/// A study's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    /// The study's name.
    pub study: String,
    /// Whether the quick variant ran.
    pub quick: bool,
    /// Measured figures, by name.
    pub figures: Vec<(String, f64)>,
    /// The checks.
    pub checks: Vec<Check>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Wall time, seconds.
    pub seconds: f64,
    /// All checks passed.
    pub passed: bool,
}

impl Verdict {
    /// An empty verdict for `study`.
    pub fn new(study: &str, quick: bool) -> Self {
        Verdict {
            study: study.to_string(),
            quick,
            figures: Vec::new(),
            checks: Vec::new(),
            files: Vec::new(),
            seconds: 0.0,
            passed: true,
        }
    }

    /// Records a figure.
    pub fn figure(&mut self, name: impl Into<String>, value: f64) {
        self.figures.push((name.into(), value));
    }

    /// Records a check.
    pub fn check(&mut self, c: Check) {
        self.passed &= c.passed;
        self.checks.push(c);
    }

    /// One JSON object.
    pub fn to_json(&self) -> String {
        let figures: serde_json::Map<String, serde_json::Value> = self
            .figures
            .iter()
            .map(|(k, v)| (k.clone(), finite_json(*v)))
            .collect();
        let checks: Vec<serde_json::Value> = self
            .checks
            .iter()
            .map(|c| {
                serde_json::json!({
                    "what": c.what,
                    "measured": finite_json(c.measured),
                    "limit": finite_json(c.limit),
                    "relation": c.relation,
                    "passed": c.passed,
                })
            })
            .collect();
        serde_json::json!({
            "study": self.study,
            "quick": self.quick,
            "figures": figures,
            "checks": checks,
            "files": self.files,
            "seconds": self.seconds,
            "verdict": if self.passed { "pass" } else { "fail" },
        })
        .to_string()
    }
}

fn finite_json(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}{}: {} ({:.1} s)",
            self.study,
            if self.quick { " (quick)" } else { "" },
            if self.passed { "PASS" } else { "FAIL" },
            self.seconds
        )?;
        for (k, v) in &self.figures {
            writeln!(f, "  {k:<44} {v:.6}")?;
        }
        for c in &self.checks {
            writeln!(
                f,
                "  [{}] {}: {:.4} {} {:.4}",
                if c.passed { "ok" } else { "MISS" },
                c.what,
                c.measured,
                c.relation,
                c.limit
            )?;
        }
        for p in &self.files {
            writeln!(f, "  wrote {}", p.display())?;
        }
        Ok(())
    }
}
