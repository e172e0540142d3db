//! Image snapshots. Goldens live in `tests/snapshots/<name>.png` and are rendered by lavapipe
//! (Debian's mesa-vulkan-drivers). Every image test compares under `fabco_render::compare::ImageTolerance::SNAPSHOT`;
//! `UPDATE_SNAPSHOTS=1` blesses the current image as the golden. On a mismatch the test
//! writes `<name>.new.png` and `<name>.diff.png` beside the golden (ignored by git).

use std::path::PathBuf;

use fabco_render::Image;
use fabco_render::compare::{ImageTolerance, compare_images};
use fabco_render::export::{load_png, save_png};

/// Folder of the goldens.
pub fn snapshot_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("snapshots")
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
    let tol = ImageTolerance::SNAPSHOT;
    let d = compare_images(&expected, image, &tol);
    if !d.within {
        save_png(image, &new_path).expect("write new image");
        save_png(&d.diff, &dir.join(format!("{name}.diff.png"))).expect("write diff");
        panic!(
            "`{name}`: {} pixels ({:.3}%) differ by more than {} (allowed {:.3}%); see {}",
            d.differing_pixels,
            d.differing_fraction * 100.0,
            tol.channel_tolerance,
            tol.max_differing_fraction * 100.0,
            new_path.display()
        );
    }
    let _ = std::fs::remove_file(&new_path);
}
