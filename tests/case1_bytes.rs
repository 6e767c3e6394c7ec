//! The paper's case 1, run twice through the binary, gives identical bytes.

use std::process::Command;

#[test]
fn case1_gives_identical_bytes_on_two_runs() {
    let base = std::env::temp_dir().join(format!("esosmc-case1-bytes-{}", std::process::id()));
    let run = |name: &str| {
        let dir = base.join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_esosmc"))
            .args(["run", "scenarios/paper/case1.toml", "--json", "--out"])
            .arg(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let csv = std::fs::read(dir.join("timeseries.csv")).unwrap();
        let json = std::fs::read(dir.join("metrics.json")).unwrap();
        (out.stdout, csv, json)
    };
    let a = run("a");
    let b = run("b");
    // 10 001 samples and a header, both controllers.
    assert_eq!(a.1.iter().filter(|&&c| c == b'\n').count(), 10_002);
    assert!(a.2.starts_with(b"{"));
    assert!(a.0 == b.0, "stdout differs");
    assert!(a.1 == b.1, "timeseries.csv differs");
    assert!(a.2 == b.2, "metrics.json differs");
    let _ = std::fs::remove_dir_all(&base);
}
