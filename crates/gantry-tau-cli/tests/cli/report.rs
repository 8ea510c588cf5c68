//! The report of a default `reproduce` run: under 10 MB with the time series decimated, and a
//! self-contained `report.html` that holds every figure and table of `report.md`.

use std::path::Path;

use crate::util::gantry;

/// Total size of the files below `dir`, bytes.
fn size_of(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let meta = e.metadata().unwrap();
            if meta.is_dir() {
                size_of(&e.path())
            } else {
                meta.len()
            }
        })
        .sum()
}

/// `s` escaped as pulldown-cmark escapes table cells.
fn escaped(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The figures `![caption](path)` of a Markdown text.
fn figures(md: &str) -> Vec<(String, String)> {
    md.lines()
        .filter_map(|l| {
            let l = l.trim().strip_prefix("![")?;
            let (caption, rest) = l.split_once("](")?;
            Some((caption.to_owned(), rest.strip_suffix(')')?.to_owned()))
        })
        .collect()
}

/// The tables of a Markdown text: their rows (without the `|---|` line), cells trimmed.
fn tables(md: &str) -> Vec<Vec<Vec<String>>> {
    let mut out: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in md.lines() {
        let line = line.trim();
        if !line.starts_with('|') {
            in_table = false;
            continue;
        }
        if !in_table {
            out.push(Vec::new());
            in_table = true;
        }
        if line.starts_with("|---") {
            continue;
        }
        let cells = line
            .trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_owned());
        out.last_mut().unwrap().push(cells.collect());
    }
    out
}

#[test]
fn default_report_is_small_and_its_html_is_self_contained_and_complete() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = gantry()
        .args(["reproduce", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // 67 MB with every sample (before `--log-every`); the default writes every 20th.
    let total = size_of(&out);
    assert!(total < 10_000_000, "report is {total} bytes");
    let csv = std::fs::read_to_string(out.join("control/sim_paper.csv")).unwrap();
    let t: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(t.len(), 1001, "20 s at 1 kHz, every 20th sample");
    assert!((t[1] - 0.02).abs() < 1e-12 && (t[1000] - 20.0).abs() < 1e-9);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("every 20th sample"), "decimation not stated");

    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    // Self-contained: nothing to load, from a file or the network.
    for needle in [
        "http:", "https:", "<script", "<link", "<img", "src=", "href=", "url(", "@import",
    ] {
        assert!(!html.contains(needle), "report.html contains `{needle}`");
    }
    // Every figure, inline: its SVG (after the root tag) and its caption.
    let figs = figures(&md);
    // Fig. 5, its histogram, the robot drawing, Figs. 7, 8, the TCP error, the general model's
    // Fig. 5 (beyond the paper); Fig. 8 before and after the dynamic identification.
    assert_eq!(figs.len(), 9, "{figs:?}");
    assert_eq!(html.matches("<svg ").count(), figs.len());
    for (caption, png) in &figs {
        let svg = std::fs::read_to_string(out.join(png).with_extension("svg")).unwrap();
        let body = &svg[svg.find('>').unwrap() + 1..];
        assert!(html.contains(body.trim_end()), "{png} is not inlined");
        assert!(
            html.contains(&format!("<figcaption>{caption}</figcaption>")),
            "{caption}"
        );
    }
    // Every table, every row.
    let tabs = tables(&md);
    // Table I, its extension by the general model's links and tracks, the validation, the
    // control runs, the general model (beyond the paper), the identified base parameters, the
    // time-optimal helix planned with the nominal and the identified model.
    assert_eq!(tabs.len(), 8);
    assert_eq!(html.matches("<table>").count(), tabs.len());
    let rows: usize = tabs.iter().map(Vec::len).sum();
    assert_eq!(html.matches("<tr>").count(), rows);
    for row in tabs.iter().flatten() {
        let cells: Vec<String> = row.iter().map(|c| escaped(c)).collect();
        let (first, last) = (&cells[0], &cells[cells.len() - 1]);
        assert!(
            html.contains(&format!("<td>{first}</td>")) || html.contains(&format!(">{first}</th>")),
            "row `{first}` missing"
        );
        assert!(html.contains(last.as_str()), "cell `{last}` missing");
    }
    // Written like every other file of the run: listed in the manifest, no temporary left.
    let manifest = std::fs::read_to_string(out.join("manifest.txt")).unwrap();
    assert!(manifest.lines().any(|l| l == "report.html"));
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
