//! Image snapshots. Goldens live in `tests/snapshots/<name>.png` and are rendered by lavapipe
//! (Debian's mesa-vulkan-drivers). Every image test compares through [`snapshot_options`];
//! `UPDATE_SNAPSHOTS=1` blesses the current image as the golden. On a mismatch the test
//! writes `<name>.new.png` and `<name>.diff.png` beside the golden (ignored by git).

use std::path::PathBuf;

use fabco_render::Image;
use fabco_render::export::{load_png, save_png};

/// How closely an image must match its golden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotOptions {
    /// A pixel differs when any channel differs by more than this.
    pub channel_tolerance: u8,
    /// At most this fraction of pixels may differ.
    pub max_differing_fraction: f64,
}

/// The one set of options every snapshot uses.
pub fn snapshot_options() -> SnapshotOptions {
    SnapshotOptions {
        channel_tolerance: 6,
        max_differing_fraction: 0.002,
    }
}

/// Folder of the goldens.
pub fn snapshot_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("snapshots")
}

/// Pixels differing beyond the tolerance, and a diff image (red where they differ).
pub fn compare(a: &Image, b: &Image, opts: &SnapshotOptions) -> (usize, Image) {
    let mut diff = Image {
        width: a.width,
        height: a.height,
        rgba: Vec::with_capacity(a.rgba.len()),
    };
    let mut n = 0;
    for (pa, pb) in a.rgba.chunks(4).zip(b.rgba.chunks(4)) {
        let differs = pa
            .iter()
            .zip(pb)
            .any(|(x, y)| x.abs_diff(*y) > opts.channel_tolerance);
        if differs {
            n += 1;
            diff.rgba.extend([255, 0, 0, 255]);
        } else {
            let grey = (u16::from(pa[0]) + u16::from(pa[1]) + u16::from(pa[2])) / 6 + 128;
            let g = grey.min(255) as u8;
            diff.rgba.extend([g, g, g, 255]);
        }
    }
    (n, diff)
}

/// Compare `image` with the golden `name`, or bless it when `UPDATE_SNAPSHOTS` is set.
pub fn assert_snapshot(name: &str, image: &Image) {
    let dir = snapshot_dir();
    let golden = dir.join(format!("{name}.png"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(&dir).expect("create snapshot folder");
        save_png(image, &golden).expect("write golden");
        return;
    }
    let expected = load_png(&golden).unwrap_or_else(|e| {
        panic!(
            "no golden for `{name}` ({e}); render it with UPDATE_SNAPSHOTS=1 and look at it before committing"
        )
    });
    let new_path = dir.join(format!("{name}.new.png"));
    if (expected.width, expected.height) != (image.width, image.height) {
        save_png(image, &new_path).expect("write new image");
        panic!(
            "`{name}`: size {}x{} differs from the golden's {}x{}",
            image.width, image.height, expected.width, expected.height
        );
    }
    let opts = snapshot_options();
    let (n, diff) = compare(&expected, image, &opts);
    let fraction = n as f64 / f64::from(image.width * image.height);
    if fraction > opts.max_differing_fraction {
        save_png(image, &new_path).expect("write new image");
        save_png(&diff, &dir.join(format!("{name}.diff.png"))).expect("write diff");
        panic!(
            "`{name}`: {n} pixels ({:.3}%) differ by more than {} (allowed {:.3}%); see {}",
            fraction * 100.0,
            opts.channel_tolerance,
            opts.max_differing_fraction * 100.0,
            new_path.display()
        );
    }
    let _ = std::fs::remove_file(&new_path);
}
