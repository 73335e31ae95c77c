//! A split run on a real Slurm (scripts/slurm-test.sh): a single-node
//! cluster started on this machine, the plan's array and join jobs, one
//! array task killed and re-run alone. Where the script cannot run (not
//! root, no apt-get and no Slurm) it says so in one line and this passes.

use std::process::Command;

#[test]
fn split_run_on_a_real_single_node_slurm() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new("timeout")
        .args(["600", &format!("{root}/scripts/slurm-test.sh")])
        .arg(env!("CARGO_BIN_EXE_adaptone"))
        .output()
        .expect("running scripts/slurm-test.sh");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(77) {
        eprintln!("{}", stdout.trim());
        assert!(stdout.starts_with("slurm-test: skipped"), "{stdout}");
        return;
    }
    assert!(
        out.status.success(),
        "scripts/slurm-test.sh failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("slurm-test: ok"), "{stdout}");
    eprintln!("{}", stdout.trim());
}
