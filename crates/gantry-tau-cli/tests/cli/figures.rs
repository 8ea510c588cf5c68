//! Figures: the robot drawing of `robot show --plot`, the workspace views, the size and
//! resolution options.

use std::path::Path;

use crate::util::gantry;

/// The pixel size `(width, height)` in the header of a PNG file.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

/// The text of an SVG file, checked to be one.
fn svg(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("<svg") && text.trim_end().ends_with("</svg>"));
    text
}

#[test]
fn robot_show_plot_draws_the_robot_and_keeps_the_file_on_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let plain = gantry().args(["robot", "show"]).output().unwrap();
    let out = gantry()
        .args(["robot", "show", "--plot"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Standard output is still exactly the robot file.
    assert_eq!(out.stdout, plain.stdout);
    assert!(String::from_utf8_lossy(&out.stderr).contains("robot.svg"));
    let text = svg(&dir.path().join("robot.svg"));
    for part in [
        "x-y view", "x-z view", "y-z view", "tracks", "carts", "plate", "TCP",
    ] {
        assert!(text.contains(part), "the drawing lacks {part:?}");
    }
    assert_eq!(png_size(&dir.path().join("robot.png")), (1500, 620));
}

#[test]
fn plot_dpi_scales_the_png_and_plot_width_the_layout() {
    let dir = tempfile::tempdir().unwrap();
    let status = gantry()
        .args(["robot", "show", "sec2d-test", "--plot-dpi", "192", "--plot"])
        .arg(dir.path())
        .output()
        .unwrap()
        .status;
    assert!(status.success());
    assert_eq!(png_size(&dir.path().join("robot.png")), (3000, 1240));
    let status = gantry()
        .args(["robot", "show", "--plot-width", "750", "--plot"])
        .arg(dir.path())
        .output()
        .unwrap()
        .status;
    assert!(status.success());
    assert_eq!(png_size(&dir.path().join("robot.png")), (750, 310));
    assert!(svg(&dir.path().join("robot.svg")).contains("width=\"750\""));
}

#[test]
fn plot_options_out_of_range_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        ["--plot-dpi", "10"],
        ["--plot-dpi", "601"],
        ["--plot-width", "50"],
        ["--plot-width", "x"],
    ] {
        let out = gantry()
            .args(["robot", "show", "--plot"])
            .arg(dir.path())
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
    assert!(!dir.path().join("robot.png").exists());
}

#[test]
fn workspace_writes_three_views_sharing_one_colour_scale() {
    let dir = tempfile::tempdir().unwrap();
    let out = gantry()
        .args(["workspace", "--n", "5", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut ends = Vec::new();
    for (stem, axes) in [
        ("workspace_slice", ("x [m]", "y [m]")),
        ("workspace_xz", ("x [m]", "z [m]")),
        ("workspace_yz", ("y [m]", "z [m]")),
    ] {
        let text = svg(&dir.path().join(format!("{stem}.svg")));
        assert!(text.contains(axes.0) && text.contains(axes.1), "{stem}");
        assert!(dir.path().join(format!("{stem}.png")).exists());
        let max = text
            .split("max ")
            .nth(1)
            .unwrap()
            .split('<')
            .next()
            .unwrap();
        ends.push(max.to_owned());
    }
    assert!(ends.iter().all(|e| *e == ends[0]), "{ends:?}");
}

#[test]
fn workspace_says_which_layer_the_slice_shows() {
    let dir = tempfile::tempdir().unwrap();
    let out = crate::util::gantry()
        .args(["workspace", "--n", "7", "--slice-z", "-0.7", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("x-y view at z = ") && text.contains("nearest to --slice-z -0.7"),
        "{text}"
    );
}
