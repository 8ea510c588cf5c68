//! Tests of the G-code subset.
use super::*;
use crate::motion::path::TcpPath;
use std::f64::consts::{FRAC_PI_2, PI};

const OPTIONS: GcodeOptions = GcodeOptions {
    start: [0.6, 2.1, -0.5],
    origin: [0.5, 2.0, -0.7],
};

fn read(text: &str) -> Program {
    parse(text, &OPTIONS).unwrap_or_else(|e| panic!("{e}"))
}

/// The program point (mm) in the robot frame (m).
fn at(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::from(OPTIONS.origin) + Vec3::new(x, y, z) * 1e-3
}

fn assert_near(a: Vec3, b: Vec3, what: &str) {
    // Coordinates of order 1 m, read from decimal text: a few ulps.
    assert!((a - b).norm() < 1e-12, "{what}: {a:?} vs {b:?}");
}

fn end_of(segment: &Segment) -> Vec3 {
    let path = TcpPath::new(vec![*segment]).unwrap();
    path.at(path.length())[0]
}

fn assert_line(m: &Move, from: Vec3, to: Vec3) {
    let Segment::Line { from: f, to: t } = m.segment else {
        panic!("line {}: not a line: {:?}", m.line, m.segment)
    };
    assert_near(Vec3::from(f), from, "line start");
    assert_near(Vec3::from(t), to, "line end");
}

fn assert_arc(m: &Move, centre: Vec3, sweep: f64, end: Vec3) {
    let Segment::Arc {
        centre: c,
        axis,
        start,
        sweep: w,
        rise,
    } = m.segment
    else {
        panic!("line {}: not an arc: {:?}", m.line, m.segment)
    };
    assert_eq!(axis, [0.0, 0.0, 1.0]);
    assert_near(
        Vec3::new(c[0], c[1], 0.0),
        Vec3::new(centre.x, centre.y, 0.0),
        "centre",
    );
    assert!((w - sweep).abs() < 1e-12, "sweep {w} vs {sweep}");
    assert!((start[2] + rise - end.z).abs() < 1e-12, "rise");
    assert_near(end_of(&m.segment), end, "arc end");
}

const POCKET: &str = "%
O1000 (pocket 40 x 40 mm, corner radius 10 mm)
N10 G21 G90 G17 G94
N20 G0 Z5. S12000 M3
N30 X10. Y0.
N40 G1 Z-1. F300
N50 G2 X0. Y10. I0. J10. F600
N60 G1 Y30.
N70 G2 X10. Y40. I10. J0.
N80 G1 X30.
N90 G2 X40. Y30. I0. J-10.
N100 G1 Y10.
N110 G2 X30. Y0. I-10. J0.
N120 G3 X20. Y10. I-10. J0. ; lead out
N130 G0 Z5.
N140 M30
%
";

#[test]
fn a_pocket_is_read_into_its_lines_and_arcs() {
    let p = read(POCKET);
    let m = &p.moves;
    assert_eq!(m.len(), 12);
    // Z alone: x and y stay where the TCP started.
    let up = Vec3::new(OPTIONS.start[0], OPTIONS.start[1], at(0.0, 0.0, 5.0).z);
    assert_line(&m[0], Vec3::from(OPTIONS.start), up);
    assert_line(&m[1], up, at(10.0, 0.0, 5.0));
    assert_line(&m[2], at(10.0, 0.0, 5.0), at(10.0, 0.0, -1.0));
    assert_arc(&m[3], at(10.0, 10.0, 0.0), -FRAC_PI_2, at(0.0, 10.0, -1.0));
    assert_line(&m[4], at(0.0, 10.0, -1.0), at(0.0, 30.0, -1.0));
    assert_arc(&m[5], at(10.0, 30.0, 0.0), -FRAC_PI_2, at(10.0, 40.0, -1.0));
    assert_line(&m[6], at(10.0, 40.0, -1.0), at(30.0, 40.0, -1.0));
    assert_arc(&m[7], at(30.0, 30.0, 0.0), -FRAC_PI_2, at(40.0, 30.0, -1.0));
    assert_line(&m[8], at(40.0, 30.0, -1.0), at(40.0, 10.0, -1.0));
    assert_arc(&m[9], at(30.0, 10.0, 0.0), -FRAC_PI_2, at(30.0, 0.0, -1.0));
    assert_arc(&m[10], at(20.0, 0.0, 0.0), FRAC_PI_2, at(20.0, 10.0, -1.0));
    assert_line(&m[11], at(20.0, 10.0, -1.0), at(20.0, 10.0, 5.0));
    let lines: Vec<usize> = m.iter().map(|m| m.line).collect();
    assert_eq!(lines, [4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]);
    assert_eq!(m[0].feed, None);
    assert_eq!(m[1].feed, None);
    assert!((m[2].feed.unwrap() - 0.005).abs() < 1e-15, "300 mm/min");
    assert!(
        m[3..11]
            .iter()
            .all(|m| (m.feed.unwrap() - 0.01).abs() < 1e-15)
    );
    assert_eq!(m[11].feed, None);
    // End to end, and the pocket's contour (moves 3..=9) is tangent-continuous.
    let segments: Vec<Segment> = m.iter().map(|m| m.segment).collect();
    TcpPath::new(segments.clone()).unwrap();
    assert!(
        TcpPath::new(segments[3..10].to_vec())
            .unwrap()
            .corners()
            .is_empty()
    );
    let noted: Vec<usize> = p.notes.iter().map(|n| n.line).collect();
    assert_eq!(noted, [2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]);
    assert_eq!(p.notes[2].text, "ignored N20 S12000 M3");
    assert_eq!(p.notes[14].text, "ignored N140 M30");
}

#[test]
fn inch_mode_scales_coordinates_centres_and_feed() {
    let p = read("G20 G0 X1. Y2. Z-.5\nG1 X2 F10\nG2 X1 Y3 I0 J1\nG21 G1 X0 Y0");
    let inch = 0.0254;
    let o = Vec3::from(OPTIONS.origin);
    let p1 = o + Vec3::new(1.0, 2.0, -0.5) * inch;
    let p2 = o + Vec3::new(2.0, 2.0, -0.5) * inch;
    let p3 = o + Vec3::new(1.0, 3.0, -0.5) * inch;
    assert_line(&p.moves[0], Vec3::from(OPTIONS.start), p1);
    assert_line(&p.moves[1], p1, p2);
    assert!((p.moves[1].feed.unwrap() - 10.0 * inch / 60.0).abs() < 1e-15);
    assert_arc(
        &p.moves[2],
        o + Vec3::new(2.0, 3.0, 0.0) * inch,
        -FRAC_PI_2,
        p3,
    );
    assert_line(&p.moves[3], p3, Vec3::new(o.x, o.y, p3.z));
}

#[test]
fn incremental_mode_adds_to_the_position() {
    let p = read("G91 G0 X10 Y10\nG1 X5 F100\nX5 Y-5\nG3 X-10 Y0 I-5 J0\nG90 G0 X0 Y0");
    let s = Vec3::from(OPTIONS.start);
    let mm = |x, y| s + Vec3::new(x, y, 0.0) * 1e-3;
    assert_line(&p.moves[0], s, mm(10.0, 10.0));
    assert_line(&p.moves[1], mm(10.0, 10.0), mm(15.0, 10.0));
    assert_line(&p.moves[2], mm(15.0, 10.0), mm(20.0, 5.0));
    assert_arc(&p.moves[3], mm(15.0, 5.0), PI, mm(10.0, 5.0));
    assert_line(&p.moves[4], mm(10.0, 5.0), Vec3::new(0.5, 2.0, s.z));
}

#[test]
fn r_arcs_take_the_minor_arc_for_positive_r_and_the_major_for_negative() {
    let cases = [
        ("G2", "R10", at(10.0, -10.0, 0.0), -FRAC_PI_2),
        ("G2", "R-10", at(20.0, 0.0, 0.0), -3.0 * FRAC_PI_2),
        ("G3", "R10", at(20.0, 0.0, 0.0), FRAC_PI_2),
        ("G3", "R-10.", at(10.0, -10.0, 0.0), 3.0 * FRAC_PI_2),
    ];
    for (g, r, centre, sweep) in cases {
        let p = read(&format!("G0 X10 Y0 Z0\n{g} X20 Y-10 {r} F600"));
        assert_arc(&p.moves[1], centre, sweep, at(20.0, -10.0, 0.0));
    }
    // A half circle: the chord is the diameter.
    let p = read("G0 X0 Y0 Z0\nG3 X20 Y0 R10 F600");
    assert_arc(&p.moves[1], at(10.0, 0.0, 0.0), PI, at(20.0, 0.0, 0.0));
}

#[test]
fn a_z_word_on_an_arc_makes_a_helix_and_i_j_alone_a_full_circle() {
    let p = read("G0 X10 Y0 Z0\nG3 X10 Y0 Z-2 I-10 J0 F600\nG2 X0 Y10 Z1 I-10\nG2 I5");
    assert_arc(&p.moves[1], at(0.0, 0.0, 0.0), TAU, at(10.0, 0.0, -2.0));
    let Segment::Arc { rise, .. } = p.moves[1].segment else {
        unreachable!()
    };
    assert!((rise + 0.002).abs() < 1e-15);
    assert_arc(
        &p.moves[2],
        at(0.0, 0.0, 0.0),
        -3.0 * FRAC_PI_2,
        at(0.0, 10.0, 1.0),
    );
    assert_arc(&p.moves[3], at(5.0, 10.0, 0.0), -TAU, at(0.0, 10.0, 1.0));
    let segments: Vec<Segment> = p.moves.iter().map(|m| m.segment).collect();
    TcpPath::new(segments).unwrap();
}

#[test]
fn arc_centres_absolute_with_g90_1_and_ends_fitted_within_the_tolerance() {
    let p = read("G0 X10 Y0 Z0\nG90.1 G3 X0 Y10 I0 J0 F600");
    assert_arc(
        &p.moves[1],
        at(0.0, 0.0, 0.0),
        FRAC_PI_2,
        at(0.0, 10.0, 0.0),
    );
    // The end 3 µm off the circle (rounded CAM output): fitted through both ends.
    let p = read("G0 X10 Y0 Z0\nG3 X0 Y10.003 I-10 J0 F600");
    assert_near(
        end_of(&p.moves[1].segment),
        at(0.0, 10.003, 0.0),
        "fitted end",
    );
}

#[test]
fn numbers_letters_and_comments_in_their_usual_forms() {
    let p = read("g1 x1. y-.5 z+2 f100 (a comment) ; another\n\n(only a comment)\n  %\nG01X2Y0");
    assert_line(&p.moves[0], Vec3::from(OPTIONS.start), at(1.0, -0.5, 2.0));
    assert_line(&p.moves[1], at(1.0, -0.5, 2.0), at(2.0, 0.0, 2.0));
    assert_eq!(p.moves[1].line, 5);
    assert!(p.notes.is_empty());
}

#[test]
fn ignored_words_give_one_note_per_line() {
    let p = read("N10 G40 G49 G80 G54 M3 S1000 T1\nG64 P0.01 G98\nG0 X1\nG0 X1\nM30\nG0 X2\n%");
    assert_eq!(p.moves.len(), 1);
    let notes: Vec<(usize, &str)> = p.notes.iter().map(|n| (n.line, n.text.as_str())).collect();
    assert_eq!(
        notes,
        [
            (1, "ignored N10 G40 G49 G80 G54 M3 S1000 T1"),
            (2, "ignored G64 G98 P0.01"),
            (4, "G0 of zero length skipped"),
            (5, "ignored M30"),
            (5, "M30 ends the program: the 1 lines after it are not read"),
        ]
    );
}

/// Each refused line, as the third line of a program, with the word its error names
/// and the error's variant.
const REFUSED: &[(&str, &str, &str)] = &[
    ("G18", "G18", "Unsupported"),
    ("G19 X1", "G19", "Unsupported"),
    ("G4 P1", "G4", "Unsupported"),
    ("G28", "G28", "Unsupported"),
    ("G41 D1", "G41", "Unsupported"),
    ("G42.1 D1", "G42.1", "Unsupported"),
    ("G43 H1", "G43", "Unsupported"),
    ("G55", "G55", "Unsupported"),
    ("G59.1", "G59.1", "Unsupported"),
    ("G53 G0 X1", "G53", "Unsupported"),
    ("G81 X1 Y1 Z-1 R1 F100", "G81", "Unsupported"),
    ("G92 X0", "G92", "Unsupported"),
    ("G93", "G93", "Unsupported"),
    ("G1.5", "G1.5", "Unsupported"),
    ("G-1", "G-1", "Unsupported"),
    ("G1 X1", "G1", "MissingFeed"),
    ("Q1", "Q1", "Unsupported"),
    ("K1", "K1", "Unsupported"),
    ("P1", "P1", "Unsupported"),
    ("G0 X1e400", "E400", "Unsupported"),
    ("G0 XNaN", "X", "BadNumber"),
    ("G0 X-", "X-", "BadNumber"),
    ("G0 X.", "X.", "BadNumber"),
    ("G0 X1000000001", "X1000000001", "BadNumber"),
    ("G1 X1 F0", "F0", "NonPositiveFeed"),
    ("G1 X1 F-5", "F-5", "NonPositiveFeed"),
    ("G2 X10 Y0 I3 J0 F100", "G2", "ArcRadiusMismatch"),
    ("G3 X10 Y0 R2 F100", "G3", "ChordTooLong"),
    ("G2 X0 Y0 R5 F100", "G2", "DegenerateArc"),
    ("G2 X0 Y0 I0 J0 F100", "G2", "DegenerateArc"),
    ("G2 X1 Y1 F100", "G2", "MissingArcCentre"),
    ("G2 X1 R1 I1 F100", "R and I/J", "Conflicting"),
    ("G1 X1 I1 F100", "I1", "Unsupported"),
    ("G0 X1 X2", "X appears twice", "DuplicateWord"),
    ("G0 G1 X1", "G0 and G1", "Conflicting"),
    ("G20 G21", "G20 and G21", "Conflicting"),
    ("G1 X1 F100 (unclosed", "not closed", "UnclosedComment"),
    ("#1=5", "'#'", "UnexpectedCharacter"),
    ("G0 X1 ü", "'ü'", "UnexpectedCharacter"),
    ("/G0 X1", "'/'", "UnexpectedCharacter"),
];

#[test]
fn every_refusal_names_its_line_and_word() {
    for (text, word, variant) in REFUSED {
        let program = format!("G21 G90\nG0 X0 Y0 Z0\n{text}\nG0 X5");
        let e = parse(&program, &OPTIONS).expect_err(text);
        assert!(format!("{e:?}").starts_with(variant), "{text}: {e:?}");
        let message = e.to_string();
        assert!(message.starts_with("line 3: "), "{text}: {message}");
        assert!(message.contains(word), "{text}: {message}");
    }
    let e = parse("G21\nX1", &OPTIONS).unwrap_err();
    assert_eq!(e, GcodeError::NoMotionMode { line: 2 });
}

#[test]
fn a_nearly_full_circle_missing_its_start_is_refused_not_bent() {
    // The end 4 µm outside and 4 µm before the start: the radius differs by 4 µm (within
    // the tolerance), but the circle through both ends is 7 mm away.
    let e = parse("G0 X10 Y0 Z0\nG3 X10.004 Y-0.004 I-10 J0 F600", &OPTIONS).unwrap_err();
    assert!(
        matches!(e, GcodeError::ArcEndOffCircle { line: 2, .. }),
        "{e}"
    );
}

#[test]
fn hostile_input_gives_errors() {
    for text in ["", "\n\n", "%\n%", "(nothing)\n; at all", "G21 G90 F100"] {
        assert!(
            matches!(parse(text, &OPTIONS), Err(GcodeError::Empty { .. })),
            "{text:?}"
        );
    }
    let huge = format!("G0 X{}", "9".repeat(400));
    assert!(matches!(
        parse(&huge, &OPTIONS),
        Err(GcodeError::BadNumber { line: 1, .. })
    ));
    // The largest number accepted still gives finite segments.
    let p = read("G0 X1000000000 Y-1000000000\nG1 X-1000000000 F1000000000");
    assert!(
        p.moves
            .iter()
            .all(|m| TcpPath::new(vec![m.segment]).is_ok())
    );
    let mut bad = OPTIONS;
    bad.origin[1] = f64::NAN;
    assert!(matches!(
        parse("G0 X1", &bad),
        Err(GcodeError::BadOption {
            line: 0,
            option: "origin",
            ..
        })
    ));
}

proptest::proptest! {
    #[test]
    fn no_input_panics(text in "\\PC{0,200}") {
        let _ = parse(&text, &OPTIONS);
    }

    #[test]
    fn no_gcode_like_input_panics(
        text in "([GXYZIJRFgxyz] ?[-+]?[0-9]{0,4}\\.?[0-9]{0,3} ?\\n?){0,24}"
    ) {
        if let Ok(p) = parse(&text, &OPTIONS) {
            let segments = p.moves.iter().map(|m| m.segment).collect();
            let path = TcpPath::new(segments);
            proptest::prop_assert!(path.is_ok(), "{:?}: {:?}", path, p.moves);
        }
    }
}
