//! A Markdown report as one self-contained HTML page: text and tables converted, every figure
//! inlined as SVG, the style sheet embedded. The page loads nothing: no script, style sheet,
//! font or image from a file or the network, so it can be mailed or archived as one file.

use pulldown_cmark::{Event, Options, Parser, Tag, TagEnd};

use crate::ReportError;

/// The embedded style sheet (system fonts only).
const STYLE: &str = "\
body { font-family: system-ui, \"Segoe UI\", \"DejaVu Sans\", sans-serif; line-height: 1.5;
  color: #222; max-width: 64rem; margin: 2rem auto; padding: 0 1rem; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.3rem; margin-top: 2.5rem; } h3 { font-size: 1.1rem; }
table { border-collapse: collapse; margin: 1rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.5rem; text-align: left; }
td { font-variant-numeric: tabular-nums; }
thead th { background: #eef1f5; }
tbody tr:nth-child(even) { background: #f8f9fb; }
code { font-family: ui-monospace, \"DejaVu Sans Mono\", monospace; font-size: 0.9em;
  background: #f3f3f3; padding: 0 0.2em; }
figure { margin: 1.5rem 0; }
figure svg { display: block; max-width: 100%; height: auto; }
figcaption { font-size: 0.9rem; color: #555; }
";

/// `markdown` (CommonMark with tables) as one HTML page titled `title`.
///
/// Each image `![caption](path)` becomes a `<figure>` holding the SVG that `svg_for(path)`
/// returns, inline, with `caption` as its caption and accessible name; the SVG's `xmlns`
/// attributes are dropped (HTML does not need them) and anything before its `<svg` tag (an XML
/// declaration) is left out. Raw HTML in `markdown` is escaped, not passed through.
///
/// ```
/// let md = "# Report\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![Fig. 1](fig1.png)\n";
/// let svg = r#"<?xml version="1.0"?><svg xmlns="http://www.w3.org/2000/svg" width="10" height="10"></svg>"#;
/// let html = gantry_tau_report::html::page("Report", md, |path| {
///     assert_eq!(path, "fig1.png");
///     Ok(svg.to_owned())
/// })?;
/// assert!(html.contains("<table>") && html.contains("<figcaption>Fig. 1</figcaption>"));
/// assert!(html.contains(r#"<svg role="img" aria-label="Fig. 1" width="10" height="10">"#));
/// assert!(!html.contains("http") && !html.contains("<img"));
/// # Ok::<(), gantry_tau_report::ReportError>(())
/// ```
///
/// # Errors
/// The error of `svg_for`; [`ReportError::Html`] when what it returns has no `<svg` tag.
pub fn page<F>(title: &str, markdown: &str, mut svg_for: F) -> Result<String, ReportError>
where
    F: FnMut(&str) -> Result<String, ReportError>,
{
    let events: Vec<Event> = Parser::new_ext(markdown, Options::ENABLE_TABLES).collect();
    let mut out = Vec::with_capacity(events.len());
    let mut i = 0;
    while i < events.len() {
        match &events[i] {
            Event::Start(Tag::Image { dest_url, .. }) => {
                // The caption is the image's text, up to its end.
                let mut caption = String::new();
                i += 1;
                while i < events.len() && !matches!(events[i], Event::End(TagEnd::Image)) {
                    if let Event::Text(t) | Event::Code(t) | Event::InlineHtml(t) = &events[i] {
                        caption.push_str(t);
                    }
                    i += 1;
                }
                let svg = inline_svg(&svg_for(dest_url)?, &caption)?;
                let caption = escape(&caption);
                out.push(Event::Html(
                    format!("<figure>\n{svg}\n<figcaption>{caption}</figcaption>\n</figure>\n")
                        .into(),
                ));
            }
            // Raw HTML of the source is shown as text: the page holds only what this function
            // writes.
            Event::Html(h) | Event::InlineHtml(h) => out.push(Event::Text(h.clone())),
            e => out.push(e.clone()),
        }
        i += 1;
    }
    // A paragraph that holds only a figure is the figure (a <figure> cannot sit in a <p>).
    let mut body_events = Vec::with_capacity(out.len());
    let mut k = 0;
    while k < out.len() {
        let figure_only = matches!(out[k], Event::Start(Tag::Paragraph))
            && matches!(out.get(k + 1), Some(Event::Html(_)))
            && matches!(out.get(k + 2), Some(Event::End(TagEnd::Paragraph)));
        if figure_only {
            body_events.push(out[k + 1].clone());
            k += 3;
        } else {
            body_events.push(out[k].clone());
            k += 1;
        }
    }
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, body_events.into_iter());
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n{body}</body>\n</html>\n",
        escape(title)
    ))
}

/// `svg` from its `<svg` tag on, without the root's `xmlns` attributes, named `label`.
fn inline_svg(svg: &str, label: &str) -> Result<String, ReportError> {
    let start = svg
        .find("<svg")
        .ok_or_else(|| ReportError::Html("a figure is not an SVG (no <svg> tag)".into()))?;
    let svg = &svg[start..];
    let end = svg
        .find('>')
        .ok_or_else(|| ReportError::Html("a figure's <svg> tag is not closed".into()))?;
    let (tag, rest) = svg.split_at(end);
    let mut root = format!("<svg role=\"img\" aria-label=\"{}\"", escape(label));
    for attribute in attributes(&tag["<svg".len()..]) {
        if !attribute.starts_with("xmlns") {
            root.push(' ');
            root.push_str(attribute);
        }
    }
    Ok(format!("{root}{}", rest.trim_end()))
}

/// The `name="value"` attributes of a tag's inside (without the tag name and the `>`).
fn attributes(mut s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        let Some(eq) = s.find('=') else {
            return out;
        };
        let quote = s[eq + 1..].chars().next().unwrap_or('"');
        let value_start = eq + 2;
        let Some(len) = s.get(value_start..).and_then(|v| v.find(quote)) else {
            return out;
        };
        let end = value_start + len + 1;
        out.push(&s[..end]);
        s = &s[end..];
    }
}

/// `s` with `&`, `<`, `>` and `"` escaped for HTML text and attribute values.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SVG: &str = "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<svg width=\"900\" \
        height=\"360\" viewBox=\"0 0 900 360\" xmlns=\"http://www.w3.org/2000/svg\" \
        xmlns:xlink='http://www.w3.org/1999/xlink'>\n<text x=\"1\">a &lt; b</text>\n</svg>\n";

    #[test]
    fn figures_become_inline_svg_and_nothing_is_loaded() {
        let md = "# T\n\ntext with `code` and *emphasis*\n\n![Fig. 7 <b>](a/fig7.png)\n\n\
                  | x | y |\n|---|---|\n| 1 | 2 |\n";
        let mut asked = Vec::new();
        let html = page("T & U", md, |p| {
            asked.push(p.to_owned());
            Ok(SVG.to_owned())
        })
        .expect("page");
        assert_eq!(asked, ["a/fig7.png"]);
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("<title>T &amp; U</title>"));
        assert!(html.contains(
            "<figure>\n<svg role=\"img\" aria-label=\"Fig. 7 &lt;b&gt;\" width=\"900\" \
             height=\"360\" viewBox=\"0 0 900 360\">"
        ));
        assert!(html.contains("<text x=\"1\">a &lt; b</text>\n</svg>\n<figcaption>"));
        assert!(!html.contains("<p><figure>"), "{html}");
        assert!(html.contains("<table>") && html.contains("<td>2</td>"));
        assert!(html.contains("<code>code</code>") && html.contains("<em>emphasis</em>"));
        // Nothing refers to another resource.
        for needle in ["http", "<script", "<img", "<link", "src=", "href=", "url("] {
            assert!(!html.contains(needle), "{needle} in {html}");
        }
    }

    #[test]
    fn raw_html_in_the_source_is_text() {
        let md = "<script src=\"x.js\"></script>\n\nand <img src=\"y.png\"> inline\n";
        let html = page("T", md, |_| unreachable!("no figure")).expect("page");
        assert!(
            html.contains("&lt;script src=") && html.contains("&lt;img src="),
            "{html}"
        );
        assert!(
            !html.contains("<script") && !html.contains("<img"),
            "{html}"
        );
    }

    #[test]
    fn a_figure_that_is_not_an_svg_is_an_error() {
        let r = page("T", "![x](x.png)\n", |_| Ok("PNG".to_owned()));
        assert!(matches!(r, Err(ReportError::Html(_))), "{r:?}");
        let r = page("T", "![x](x.png)\n", |p| {
            Err(ReportError::Html(format!("no figure {p}")))
        });
        assert!(r.unwrap_err().to_string().contains("no figure x.png"));
    }
}
