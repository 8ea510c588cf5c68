//! Tests of `gantry_tau::calibration::data`: the streaming reader and its caps.

use gantry_tau::calibration::data::{LimitedReader, Limits, MeasurementReader};
use gantry_tau::calibration::{DataError, Measurement, parse_csv};

const TEXT: &str = "# tracker run 3\nz,y,x,q3,q2,q1,sigma,rx,ry,rz\n\
                    3,2,1,0.3,0.2,0.1,0.5,0,0,0.01\n# a comment\n\
                    -0.7,2.3,0.75,0.8,0.7,0.9,2e-5,0.001,0,0\n";

fn stream(text: &str, limits: Limits) -> Result<Vec<Measurement>, DataError> {
    MeasurementReader::new(text.as_bytes(), limits)?.collect()
}

#[test]
fn the_stream_reads_what_parse_csv_reads() {
    let rows = stream(TEXT, Limits::default()).unwrap();
    assert_eq!(rows, parse_csv(TEXT).unwrap().measurements);
    assert_eq!(rows.len(), 2);
    let reader = MeasurementReader::new(TEXT.as_bytes(), Limits::default()).unwrap();
    assert_eq!(reader.header()[0], "z");
}

#[test]
fn the_stream_names_line_and_column_and_stops_at_the_first_error() {
    let text = "q1,q2,q3,x,y,z\n0,0,0,1,2,3\n0,0,0,1,nan,3\n0,0,0,1,oops,3\n0,0,0,1,2,3\n";
    let items: Vec<_> = MeasurementReader::new(text.as_bytes(), Limits::default())
        .unwrap()
        .collect();
    assert_eq!(items.len(), 2, "{items:?}");
    assert!(items[0].is_ok());
    assert!(matches!(
        &items[1],
        Err(DataError::InvalidValue { line: 3, column, .. }) if column == "y"
    ));
    assert_eq!(
        stream(text, Limits::default()),
        parse_csv(text).map(|s| s.measurements)
    );
    // A header without rows streams nothing; parse_csv calls it empty.
    assert_eq!(stream("q1,q2,q3,x,y,z\n", Limits::default()), Ok(vec![]));
    assert_eq!(parse_csv("q1,q2,q3,x,y,z\n"), Err(DataError::Empty));
}

#[test]
fn the_byte_cap_is_exact() {
    let n = TEXT.len() as u64;
    let limits = |max_bytes| Limits {
        max_bytes,
        max_line: 1 << 16,
    };
    assert_eq!(stream(TEXT, limits(n)).unwrap().len(), 2);
    let e = stream(TEXT, limits(n - 1)).unwrap_err();
    assert_eq!(e, DataError::TooLarge { max_bytes: n - 1 });
    assert_eq!(
        e.to_string(),
        format!("the input is larger than the limit of {} bytes", n - 1)
    );
    // The rows before the cap are read; the cap stops the stream at once.
    let big = format!("q1,q2,q3,x,y,z\n{}", "0,0,0,1,2,3\n".repeat(10_000));
    let items: Vec<_> = MeasurementReader::new(big.as_bytes(), limits(50_000))
        .unwrap()
        .collect();
    assert!(items.len() < 10_000);
    assert_eq!(
        items.last(),
        Some(&Err(DataError::TooLarge { max_bytes: 50_000 }))
    );
    assert!(items[..items.len() - 1].iter().all(Result::is_ok));
}

#[test]
fn the_line_cap_is_exact_and_names_the_line() {
    let header = "q1,q2,q3,x,y,z\n";
    let row = "0,0,0,1,2,3\n";
    // Line 3 padded with spaces (trimmed by the reader) to exactly `max_line` bytes.
    let max_line = 64;
    let long = format!("0,0,0,1,2,{:>width$}\n", 3, width = max_line - 10);
    assert_eq!(long.len(), max_line + 1);
    let text = format!("{header}{row}{long}{row}");
    let limits = |max_line| Limits {
        max_bytes: 1 << 30,
        max_line,
    };
    assert_eq!(stream(&text, limits(max_line)).unwrap().len(), 3);
    let e = stream(&text, limits(max_line - 1)).unwrap_err();
    assert_eq!(
        e,
        DataError::LineTooLong {
            line: 3,
            max_line: max_line - 1
        }
    );
    assert_eq!(e.to_string(), "line 3 is longer than the limit of 63 bytes");
}

#[test]
fn endless_inputs_stop_at_a_cap() {
    // No newline at all (`/dev/zero`): the line cap, at once.
    let e = MeasurementReader::new(std::io::repeat(b'0'), Limits::default()).unwrap_err();
    assert_eq!(
        e,
        DataError::LineTooLong {
            line: 1,
            max_line: 1 << 16
        }
    );
    // Endless empty lines after a header: the byte cap.
    let endless = std::io::Read::chain("q1,q2,q3,x,y,z\n".as_bytes(), std::io::repeat(b'\n'));
    let limits = Limits {
        max_bytes: 1 << 20,
        max_line: 16,
    };
    let items: Vec<_> = MeasurementReader::new(endless, limits).unwrap().collect();
    assert_eq!(items, vec![Err(DataError::TooLarge { max_bytes: 1 << 20 })]);
}

#[test]
fn read_errors_and_limits_are_typed() {
    #[derive(Debug)]
    struct Broken;
    impl std::io::Read for Broken {
        fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("disk on fire"))
        }
    }
    let e = MeasurementReader::new(Broken, Limits::default()).unwrap_err();
    assert!(
        matches!(&e, DataError::Io { message } if message.contains("disk on fire")),
        "{e}"
    );
    // The limited reader alone: the error wraps the typed cap.
    let mut out = Vec::new();
    let e = std::io::Read::read_to_end(
        &mut LimitedReader::new(
            "abc\ndefgh\n".as_bytes(),
            Limits {
                max_bytes: 100,
                max_line: 4,
            },
        ),
        &mut out,
    )
    .unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
    assert_eq!(e.to_string(), "line 2 is longer than the limit of 4 bytes");
}

#[test]
fn messages_are_one_line_even_when_the_file_text_is_not() {
    let cell = "q1,q2,q3,x,y,z\n\"0\n1\",0,0,0,0,0\n";
    let e = parse_csv(cell).unwrap_err();
    assert!(matches!(&e, DataError::InvalidValue { value, .. } if value == "0\n1"));
    assert_eq!(
        e.to_string(),
        "line 2, column `q1`: `0\\n1` is not a number"
    );
    let header = "q1,q2,q3,x,y,z,\"a\r\nb\"\n0,0,0,0,0,0,0\n";
    let e = parse_csv(header).unwrap_err();
    assert!(!e.to_string().contains(['\n', '\r']), "{e}");
}

#[test]
fn the_line_cap_names_the_line_after_many_reads() {
    let text = format!(
        "q1,q2,q3,x,y,z\n{}0,0,0,1,2,{}\n",
        "0,0,0,1,2,3\n".repeat(5000),
        "3".repeat(70_000)
    );
    let items: Vec<_> = MeasurementReader::new(text.as_bytes(), Limits::default())
        .unwrap()
        .collect();
    assert_eq!(
        items.last(),
        Some(&Err(DataError::LineTooLong {
            line: 5002,
            max_line: 1 << 16
        }))
    );
}
