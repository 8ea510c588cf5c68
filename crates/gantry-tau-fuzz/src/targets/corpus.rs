//! The seed corpora and the dictionaries of the text targets.

/// The seed corpus (committed under `corpus/`) plus the embedded sample robots.
pub(super) const ROBOT_CORPUS: [(&str, &str); 2] = [
    (
        "corpus/robot/calibrated-nonparallel.toml",
        include_str!("../../corpus/robot/calibrated-nonparallel.toml"),
    ),
    (
        "corpus/robot/sec2d-truth.toml",
        include_str!("../../corpus/robot/sec2d-truth.toml"),
    ),
];

pub(super) const CSV_CORPUS: [(&str, &str); 3] = [
    (
        "corpus/csv/campaign-40.csv",
        include_str!("../../corpus/csv/campaign-40.csv"),
    ),
    (
        "corpus/csv/weights-orientation.csv",
        include_str!("../../corpus/csv/weights-orientation.csv"),
    ),
    (
        "corpus/csv/sigma-comments.csv",
        include_str!("../../corpus/csv/sigma-comments.csv"),
    ),
];

pub(super) const ROBOT_DICT: [&str; 16] = [
    "[[links]]\n",
    "[[tracks]]\n",
    "[plate]\n",
    "[assembly]\n",
    "name = \"x\"\n",
    "direction = [1e200, 1e200, 0]\n",
    "scale = 1e155\n",
    "mass = 1e154\n",
    "gravity = [0, 0, -1e308]\n",
    "stroke = [1, 0]\n",
    "length = 0\n",
    " = ",
    "[0, 0, 0]",
    "[nan, inf, -inf]",
    "\"\u{0}\u{202e}é\"",
    "unknown_key = 1\n",
];

pub(super) const CSV_DICT: [&str; 12] = [
    ",sigma",
    ",weight",
    ",rx,ry,rz",
    "\n",
    ",",
    "nan",
    "inf",
    "1e308",
    "#",
    "\"",
    ";",
    "0,0,0,0,0,0\n",
];
