//! CSV/JSON writers and plots (SVG and PNG) for gantry-tau results, the paper's figures
//! built from the library's result types ([`figures`]), and Markdown reports as self-contained
//! HTML pages with the figures inline ([`html`]); the report of `gantry-tau reproduce` rendered
//! from the library's result ([`reproduce`]).
//!
//! The plotting functions render the same drawing code to both an SVG file and
//! a PNG file next to each other (`<stem>.svg`, `<stem>.png`). All text uses
//! the embedded DejaVu Sans font, registered with plotters under the family
//! name [`plot::FONT_FAMILY`] on first use, so no system fonts are needed.
//!
//! Every file is written atomically ([`atomic`]): to a temporary file in the target directory,
//! renamed over the target when complete.
//!
//! Degenerate data is handled without panicking: empty series, single points,
//! constant values (the axis range is padded) and non-finite values (skipped).

pub mod atomic;
pub mod error;
pub mod figures;
pub mod html;
pub mod plot;
pub mod reproduce;
pub mod table;

pub use atomic::{
    AtomicFile, is_temporary, write_atomic, write_atomic_via_path, write_bytes_atomic,
};
pub use error::ReportError;
pub use figures::control::control_figures;
pub use figures::fig5::{
    model_label, model_style, validation_errors, validation_histogram, write_validation_plots,
};
pub use figures::robot::{mid_stroke_state, robot_drawing, write_robot_drawing};
pub use figures::view::View;
pub use figures::workspace::{
    workspace_slice, workspace_view, write_workspace_slice, write_workspace_views,
};
pub use plot::{
    ColorScatter, Figure, Histogram, LineStyle, Marker, Panel, PlotOptions, Series,
    write_color_scatter, write_color_scatter_with, write_figure, write_figure_with,
    write_histogram, write_histogram_with,
};
pub use table::{write_csv, write_csv_strings, write_json};
