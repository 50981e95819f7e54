//! Fingerprints the source of every crate that decides a verdict (world, robot, sim,
//! behaviors, trace, learn, teacher and this one), so that a results folder swept by other
//! code is refused instead of silently reused. Any change there — even a comment — makes a
//! new fingerprint: a rerun costs a minute, a stale verdict costs the report's honesty.

#[path = "src/fingerprint.rs"]
#[allow(dead_code)]
mod fingerprint;

use std::path::{Path, PathBuf};

const VERDICT_CRATES: [&str; 8] = [
    "world",
    "robot",
    "sim",
    "behaviors",
    "trace",
    "learn",
    "teacher",
    "experiment",
];

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn main() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the experiment crate sits in crates/")
        .to_path_buf();
    let mut hash = fingerprint::EMPTY;
    for name in VERDICT_CRATES {
        let root = crates.join(name);
        let mut sources = Vec::new();
        files(&root.join("src"), &mut sources);
        sources.push(root.join("Cargo.toml"));
        sources.sort();
        println!("cargo:rerun-if-changed={}", root.join("src").display());
        println!(
            "cargo:rerun-if-changed={}",
            root.join("Cargo.toml").display()
        );
        for path in sources {
            let relative = path.strip_prefix(&crates).unwrap_or(&path);
            hash = fingerprint::fold(hash, relative.to_string_lossy().as_bytes());
            hash = fingerprint::fold(hash, &std::fs::read(&path).unwrap_or_default());
        }
    }
    // Dependencies' versions decide too (a libm, a resampling RNG): the lock file pins them.
    let lock = crates.parent().map(|root| root.join("Cargo.lock"));
    if let Some(lock) = lock.filter(|l| l.exists()) {
        println!("cargo:rerun-if-changed={}", lock.display());
        hash = fingerprint::fold(hash, &std::fs::read(&lock).unwrap_or_default());
    }
    println!("cargo:rustc-env=BFUSE_VERDICT_CODE={hash:016x}");
}
