//! Link options that shrink the release `fabco` binary (144 -> 110 MB on their own, measured
//! 2026-12-22: `docs/speed-history.md`). They change only the final link: no dependency is
//! rebuilt for them.
//!
//! - `--icf=all`: one copy of functions whose machine code is identical (burn's and cubecl's
//!   generics instantiate many). Rust promises no unique function addresses, so folding is sound.
//! - `--compress-debug-sections=zlib`: the workspace's line tables, compressed in the file. std's
//!   backtraces read compressed sections, so panics still name files and lines.
//! - `-z pack-relative-relocs`: the position-independent binary's relative relocations as a
//!   compact table (DT_RELR, 5.4 MB of them), only where the glibc the binary is built on (and
//!   so runs on) reads them: 2.36 or later.
//!
//! Only for release builds for x86_64 Linux with glibc: there Rust (1.90 and later) links with
//! its bundled LLD, which knows all three. `FABCO_PLAIN_LINK=1` turns them off (a linker of your
//! own that lacks them, such as GNU ld, which has no `--icf`). Cargo reports `--profile
//! profiling` to build scripts as release too, so it links the same way: there perf names a
//! folded function by one of its copies; set `FABCO_PLAIN_LINK=1` for exact names.

use std::process::Command;

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=FABCO_PLAIN_LINK");
    let env = |name: &str| std::env::var(name).unwrap_or_default();
    let target = env("TARGET");
    if target != "x86_64-unknown-linux-gnu" || env("PROFILE") != "release" || env("FABCO_PLAIN_LINK") == "1" {
        return;
    }
    println!("cargo::rustc-link-arg-bins=-Wl,--icf=all");
    println!("cargo::rustc-link-arg-bins=-Wl,--compress-debug-sections=zlib");
    if env("HOST") == target && glibc_reads_relr() {
        println!("cargo::rustc-link-arg-bins=-Wl,-z,pack-relative-relocs");
    }
}

/// Whether this machine's glibc is 2.36 or later (`getconf GNU_LIBC_VERSION`: "glibc 2.36").
fn glibc_reads_relr() -> bool {
    let Ok(out) = Command::new("getconf").arg("GNU_LIBC_VERSION").output() else {
        return false;
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let Some(version) = text.trim().strip_prefix("glibc ") else {
        return false;
    };
    let mut parts = version.split('.').map(|p| p.parse::<u32>().unwrap_or(0));
    let (major, minor) = (parts.next().unwrap_or(0), parts.next().unwrap_or(0));
    (major, minor) >= (2, 36)
}
