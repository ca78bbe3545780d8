//! Each of the paper's section-2 checks at fast settings, with the same
//! tolerances as `larson validate`.

use larson::validate::{self, CheckResult, Fidelity};

fn check(name: &str) -> CheckResult {
    let r = validate::run(name, Fidelity::Fast, &mut validate::no_recorders).unwrap();
    eprintln!("{name}: measured {} expected {} accepted {:?} passed {} — {}", r.measured, r.expected, r.accepted, r.passed, r.detail);
    r
}

#[test]
fn probe_all() {
    for name in std::env::var("ONLY").unwrap().split(",") {
        let t = std::time::Instant::now();
        let _ = check(name);
        eprintln!("  ({:.1} s)", t.elapsed().as_secs_f64());
    }
}
