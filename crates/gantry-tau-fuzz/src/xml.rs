//! A small, strict XML 1.0 well-formedness check for the exported MJCF and URDF (no DTDs, no
//! namespaces): every character a legal XML `Char`, one root element, balanced tags, quoted
//! attributes without `<` and unique per element, valid entity and character references,
//! comments without `--`, no `]]>` in text. It returns the elements' names and decoded
//! attribute values (after XML's attribute-value normalisation of tab, newline and carriage
//! return to a space), which the export target compares with what it exported.

/// An element: its name and its attributes `(name, decoded value)`, in document order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Element {
    /// The tag name.
    pub name: String,
    /// The attributes, decoded.
    pub attributes: Vec<(String, String)>,
}

/// A legal XML 1.0 `Char`.
fn is_char(c: char) -> bool {
    matches!(c, '\t' | '\n' | '\r' | '\u{20}'..='\u{D7FF}' | '\u{E000}'..='\u{FFFD}' | '\u{10000}'..)
}

fn is_name_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_' || c == ':' || (!c.is_ascii() && is_char(c))
}

fn is_name_char(c: char) -> bool {
    is_name_start(c) || c.is_ascii_digit() || c == '-' || c == '.'
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
}

impl Parser<'_> {
    fn rest(&self) -> &str {
        &self.s[self.i..]
    }
    fn err(&self, what: &str) -> String {
        let context: String = self.rest().chars().take(40).collect();
        format!(
            "not well-formed XML at byte {}: {what} (at {context:?})",
            self.i
        )
    }
    fn eat(&mut self, prefix: &str) -> bool {
        if self.rest().starts_with(prefix) {
            self.i += prefix.len();
            true
        } else {
            false
        }
    }
    fn skip_space(&mut self) -> bool {
        let start = self.i;
        while let Some(c) = self.rest().chars().next() {
            if matches!(c, ' ' | '\t' | '\n' | '\r') {
                self.i += 1;
            } else {
                break;
            }
        }
        self.i > start
    }
    fn name(&mut self) -> Result<String, String> {
        let mut chars = self.rest().char_indices();
        match chars.next() {
            Some((_, c)) if is_name_start(c) => {}
            _ => return Err(self.err("expected a name")),
        }
        let len = chars
            .find(|(_, c)| !is_name_char(*c))
            .map_or(self.rest().len(), |(k, _)| k);
        let name = self.rest()[..len].to_owned();
        self.i += len;
        Ok(name)
    }
    /// A reference after `&`, decoded.
    fn reference(&mut self) -> Result<char, String> {
        let Some(end) = self.rest().find(';') else {
            return Err(self.err("unterminated reference"));
        };
        let body = self.rest()[..end].to_owned();
        let c = match body.as_str() {
            "lt" => Some('<'),
            "gt" => Some('>'),
            "amp" => Some('&'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            b => {
                let code = if let Some(h) = b.strip_prefix("#x") {
                    (!h.is_empty() && h.bytes().all(|x| x.is_ascii_hexdigit()))
                        .then(|| u32::from_str_radix(h, 16).ok())
                        .flatten()
                } else if let Some(d) = b.strip_prefix('#') {
                    (!d.is_empty() && d.bytes().all(|x| x.is_ascii_digit()))
                        .then(|| d.parse::<u32>().ok())
                        .flatten()
                } else {
                    None
                };
                code.and_then(char::from_u32).filter(|c| is_char(*c))
            }
        };
        let Some(c) = c else {
            return Err(self.err(&format!("invalid reference &{body};")));
        };
        self.i += end + 1;
        Ok(c)
    }
    /// Comment, processing instruction or CDATA after `<`; `Ok(false)` when none.
    fn misc(&mut self, cdata: bool) -> Result<bool, String> {
        if self.eat("<!--") {
            let Some(end) = self.rest().find("--") else {
                return Err(self.err("unterminated comment"));
            };
            if !self.rest()[end..].starts_with("-->") {
                return Err(self.err("`--` inside a comment"));
            }
            self.i += end + 3;
            return Ok(true);
        }
        if self.eat("<?") {
            let target = self.name()?;
            if target.eq_ignore_ascii_case("xml") {
                return Err(self.err("a processing instruction named xml"));
            }
            let Some(end) = self.rest().find("?>") else {
                return Err(self.err("unterminated processing instruction"));
            };
            self.i += end + 2;
            return Ok(true);
        }
        if cdata && self.eat("<![CDATA[") {
            let Some(end) = self.rest().find("]]>") else {
                return Err(self.err("unterminated CDATA section"));
            };
            self.i += end + 3;
            return Ok(true);
        }
        if self.rest().starts_with("<!") {
            return Err(self.err("a DTD or unknown markup declaration"));
        }
        Ok(false)
    }
    /// An element after its `<`; pushes it and its descendants.
    fn element(&mut self, out: &mut Vec<Element>, depth: usize) -> Result<(), String> {
        if depth > 256 {
            return Err(self.err("elements nested too deep"));
        }
        let name = self.name()?;
        let mut attributes: Vec<(String, String)> = Vec::new();
        loop {
            let spaced = self.skip_space();
            if self.eat("/>") {
                out.push(Element { name, attributes });
                return Ok(());
            }
            if self.eat(">") {
                break;
            }
            if !spaced {
                return Err(self.err("expected a space, `>` or `/>`"));
            }
            let a = self.name()?;
            self.skip_space();
            if !self.eat("=") {
                return Err(self.err("expected `=`"));
            }
            self.skip_space();
            let quote = match self.rest().chars().next() {
                Some(q @ ('"' | '\'')) => q,
                _ => return Err(self.err("an unquoted attribute value")),
            };
            self.i += 1;
            let mut value = String::new();
            loop {
                let Some(c) = self.rest().chars().next() else {
                    return Err(self.err("unterminated attribute value"));
                };
                self.i += c.len_utf8();
                match c {
                    c if c == quote => break,
                    '<' => return Err(self.err("`<` in an attribute value")),
                    '&' => value.push(self.reference()?),
                    '\t' | '\n' | '\r' => value.push(' '),
                    c => value.push(c),
                }
            }
            if attributes.iter().any(|(n, _)| *n == a) {
                return Err(self.err(&format!("attribute `{a}` given twice")));
            }
            attributes.push((a, value));
        }
        out.push(Element {
            name: name.clone(),
            attributes,
        });
        // Content.
        loop {
            if self.eat("</") {
                let end = self.name()?;
                if end != name {
                    return Err(self.err(&format!("`</{end}>` closes `<{name}>`")));
                }
                self.skip_space();
                if !self.eat(">") {
                    return Err(self.err("expected `>`"));
                }
                return Ok(());
            }
            if self.misc(true)? {
                continue;
            }
            if self.eat("<") {
                self.element(out, depth + 1)?;
                continue;
            }
            if self.rest().starts_with("]]>") {
                return Err(self.err("`]]>` in text"));
            }
            let Some(c) = self.rest().chars().next() else {
                return Err(self.err(&format!("`<{name}>` is not closed")));
            };
            self.i += c.len_utf8();
            if c == '&' {
                self.reference()?;
            }
        }
    }
}

/// The elements of `text` in document order (the root first), or why it is not well-formed.
///
/// # Errors
/// The first violation, with its byte offset.
pub fn parse(text: &str) -> Result<Vec<Element>, String> {
    if let Some((k, c)) = text.char_indices().find(|(_, c)| !is_char(*c)) {
        return Err(format!(
            "not well-formed XML: character U+{:04X} at byte {k} is not allowed in XML 1.0",
            c as u32
        ));
    }
    let mut p = Parser { s: text, i: 0 };
    if p.rest().starts_with("<?xml") {
        let Some(end) = p.rest().find("?>") else {
            return Err(p.err("unterminated XML declaration"));
        };
        p.i += end + 2;
    }
    let mut out = Vec::new();
    let mut root = false;
    loop {
        p.skip_space();
        if p.rest().is_empty() {
            break;
        }
        if p.misc(false)? {
            continue;
        }
        if root {
            return Err(p.err("content after the root element"));
        }
        if !p.eat("<") {
            return Err(p.err("text outside the root element"));
        }
        p.element(&mut out, 0)?;
        root = true;
    }
    if root {
        Ok(out)
    } else {
        Err("not well-formed XML: no root element".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_well_formed_documents() {
        let doc = "<?xml version=\"1.0\"?>\n<!-- c -->\n<robot name=\"a &amp; &#x3c;b&#62;\">\n  \
                   <link name='x'><inertial/></link><?pi x?>text &lt; <![CDATA[<&]]>\n</robot>\n";
        let e = parse(doc).unwrap();
        assert_eq!(e[0].name, "robot");
        assert_eq!(e[0].attributes, vec![("name".into(), "a & <b>".into())]);
        assert_eq!(e.len(), 3);
        let e = parse("<a n=\"x\ny\"/>").unwrap();
        assert_eq!(e[0].attributes[0].1, "x y");
    }

    #[test]
    fn rejects_what_is_not_well_formed() {
        for bad in [
            "",
            "<a>",
            "<a></b>",
            "<a/><b/>",
            "<a x=1/>",
            "<a x=\"<\"/>",
            "<a x=\"&bogus;\"/>",
            "<a x=\"&#0;\"/>",
            "<a x=\"1\" x=\"2\"/>",
            "<a>&</a>",
            "<a>]]></a>",
            "<!-- a -- b --><a/>",
            "<a x=\"\u{1}\"/>",
            "<a x=\"\u{FFFE}\"/>",
            "text<a/>",
            "<a/>text",
            "<a x=\"1\"y=\"2\"/>",
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
    }
}
