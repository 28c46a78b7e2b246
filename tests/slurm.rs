//! Scale-out on Slurm: `scripts/slurm/ci-test.sh` starts a real single-node Slurm on loopback
//! (munge, slurmctld, slurmd), submits `sweeps/smoke.json` as a job array of 3 shards with a
//! dependent merge and checks the merged data byte-identical to the unsharded run; then kills a
//! shard task mid-way (SIGKILL), resubmits, and checks the merge identical again. The daemons are
//! stopped by their PIDs at the end, also on failure. Skipped, with a `SKIPPED` line on stderr, where
//! Slurm is missing unless `ROTORSWEEP_SLURM=require` (CI), which makes a missing Slurm a failure
//! (tests/common/skip.rs).

use std::process::Command;

#[test]
fn slurm_job_array_shards_merge_identical_and_a_killed_task_resumes() {
    if crate::common::skip::slurm() {
        return;
    }
    let script = crate::common::repo_dir().join("scripts/slurm/ci-test.sh");
    let out = Command::new("bash").arg(&script).env("ROTORSWEEP", crate::common::rotorsweep_bin()).output().unwrap();
    let (so, se) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "ci-test.sh failed ({:?}):\n{so}\n{se}", out.status.code());
    assert!(so.contains("array of 3 shards + merge: identical to the unsharded run"), "{so}");
    assert!(so.contains("killed shard resubmitted and resumed"), "{so}");
}
