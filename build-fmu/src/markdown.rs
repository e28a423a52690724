//! The subset of Markdown that `docs/fmi.md` uses, to HTML: headings, paragraphs,
//! lists, pipe tables, fenced code and inline code/bold/links. Enough to render the
//! FMU's `documentation/index.html` from the repository's `docs/fmi.md`, so the two
//! never disagree. Headings get GitHub's anchor ids, so `#section` links work in both.

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline markup: `code`, **bold**, [text](url); everything else escaped.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while !rest.is_empty() {
        if let Some(after) = rest.strip_prefix('`') {
            if let Some(end) = after.find('`') {
                out.push_str(&format!("<code>{}</code>", escape(&after[..end])));
                rest = &after[end + 1..];
                continue;
            }
        }
        if let Some(after) = rest.strip_prefix("**") {
            if let Some(end) = after.find("**") {
                out.push_str(&format!("<strong>{}</strong>", inline(&after[..end])));
                rest = &after[end + 2..];
                continue;
            }
        }
        if let Some(after) = rest.strip_prefix('[') {
            if let Some((text, tail)) = after.split_once("](") {
                if let Some(end) = tail.find(')') {
                    out.push_str(&format!(
                        "<a href=\"{}\">{}</a>",
                        escape(&tail[..end]),
                        inline(text)
                    ));
                    rest = &tail[end + 1..];
                    continue;
                }
            }
        }
        let c = rest.chars().next().expect("rest is not empty");
        out.push_str(&escape(&c.to_string()));
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// Splits a pipe-table row into cells, honouring `\|` escapes.
fn cells(line: &str) -> Vec<String> {
    let inner = line.trim().trim_start_matches('|');
    let inner = inner.strip_suffix('|').unwrap_or(inner);
    let mut cells = vec![String::new()];
    let mut chars = inner.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => cells
                .last_mut()
                .expect("one cell")
                .push(chars.next().expect("peeked")),
            '|' => cells.push(String::new()),
            _ => cells.last_mut().expect("one cell").push(c),
        }
    }
    cells.into_iter().map(|c| c.trim().to_string()).collect()
}

fn list_item(line: &str) -> Option<(&'static str, &str)> {
    let t = line.trim_start();
    if let Some(rest) = t.strip_prefix("- ") {
        return Some(("ul", rest));
    }
    let digits = t.chars().take_while(|c| c.is_ascii_digit()).count();
    if digits > 0 {
        if let Some(rest) = t[digits..].strip_prefix(". ") {
            return Some(("ol", rest));
        }
    }
    None
}

/// GitHub's anchor for a heading: lower case, spaces to `-`, punctuation other than
/// `-` and `_` dropped; a repeated anchor gets `-1`, `-2`, … in order.
fn anchor(heading: &str, seen: &mut Vec<String>) -> String {
    let base: String = heading
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .flat_map(char::to_lowercase)
        .collect();
    let repeats = seen.iter().filter(|s| **s == base).count();
    seen.push(base.clone());
    if repeats == 0 {
        base
    } else {
        format!("{base}-{repeats}")
    }
}

fn indent(line: &str) -> usize {
    line.len() - line.trim_start().len()
}

/// Renders the list starting at `lines[i]` (and lists nested deeper inside it);
/// returns the index after it.
fn list(lines: &[&str], mut i: usize, body: &mut String) -> usize {
    let (kind, _) = list_item(lines[i]).expect("called on a list item");
    let level = indent(lines[i]);
    body.push_str(&format!("<{kind}>\n"));
    while i < lines.len() {
        let Some((_, first)) = list_item(lines[i]).filter(|_| indent(lines[i]) == level) else {
            break;
        };
        let mut text = vec![first.trim()];
        i += 1;
        // Deeper-indented plain lines continue the item's text.
        while i < lines.len()
            && indent(lines[i]) > level
            && list_item(lines[i]).is_none()
            && !lines[i].trim().is_empty()
        {
            text.push(lines[i].trim());
            i += 1;
        }
        body.push_str(&format!("<li>{}", inline(&text.join(" "))));
        if i < lines.len() && list_item(lines[i]).is_some() && indent(lines[i]) > level {
            body.push('\n');
            i = list(lines, i, body);
        }
        body.push_str("</li>\n");
    }
    body.push_str(&format!("</{kind}>\n"));
    i
}

/// A complete HTML page titled `title` from Markdown `md`.
pub fn to_html(title: &str, md: &str) -> String {
    let mut body = String::new();
    let mut anchors = Vec::new();
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let t = line.trim();
        if t.is_empty() || (t.starts_with("<!--") && t.ends_with("-->")) {
            i += 1;
        } else if let Some(lang) = t.strip_prefix("```") {
            let mut code = Vec::new();
            i += 1;
            while i < lines.len() && !lines[i].trim_start().starts_with("```") {
                code.push(lines[i]);
                i += 1;
            }
            i += 1;
            let class = if lang.is_empty() {
                String::new()
            } else {
                format!(" class=\"language-{}\"", escape(lang))
            };
            body.push_str(&format!(
                "<pre><code{class}>{}</code></pre>\n",
                escape(&code.join("\n"))
            ));
        } else if t.starts_with('#') {
            let level = t.chars().take_while(|&c| c == '#').count().min(6);
            let text = t[level..].trim();
            let id = anchor(text, &mut anchors);
            body.push_str(&format!(
                "<h{level} id=\"{}\">{}</h{level}>\n",
                escape(&id),
                inline(text)
            ));
            i += 1;
        } else if t.starts_with('|') {
            let header = cells(t);
            i += 2; // header and the |---| separator
            body.push_str("<table>\n<thead><tr>");
            header
                .iter()
                .for_each(|h| body.push_str(&format!("<th>{}</th>", inline(h))));
            body.push_str("</tr></thead>\n<tbody>\n");
            while i < lines.len() && lines[i].trim().starts_with('|') {
                body.push_str("<tr>");
                cells(lines[i])
                    .iter()
                    .for_each(|c| body.push_str(&format!("<td>{}</td>", inline(c))));
                body.push_str("</tr>\n");
                i += 1;
            }
            body.push_str("</tbody>\n</table>\n");
        } else if list_item(line).is_some() {
            i = list(&lines, i, &mut body);
        } else {
            let mut para = Vec::new();
            while i < lines.len() {
                let t = lines[i].trim();
                if t.is_empty()
                    || t.starts_with('#')
                    || t.starts_with('|')
                    || t.starts_with("```")
                    || list_item(lines[i]).is_some()
                {
                    break;
                }
                para.push(t);
                i += 1;
            }
            body.push_str(&format!("<p>{}</p>\n", inline(&para.join(" "))));
        }
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; line-height: 1.4; }}\n\
         table {{ border-collapse: collapse; }} th, td {{ border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; }}\n\
         code {{ background: #f3f3f3; }} pre {{ background: #f3f3f3; padding: 0.5em; overflow-x: auto; }}\n\
         </style>\n</head>\n<body>\n{}</body>\n</html>\n",
        escape(title),
        body
    )
}

#[cfg(test)]
mod tests {
    use super::to_html;

    #[test]
    fn renders_each_construct() {
        let html = to_html("t", "# Title\n\nSome `a<b` and **bold** [x](y.html).\n\n| a | b \\| c |\n|---|---|\n| 1 | 2 |\n\n- one\n  more\n- two\n  - nested\n- three\n\n```\nx < y\n```\n");
        assert!(html.contains("<h1 id=\"title\">Title</h1>"));
        assert!(html.contains("<code>a&lt;b</code>"));
        assert!(html.contains("<strong>bold</strong>"));
        assert!(html.contains("<a href=\"y.html\">x</a>"));
        assert!(html.contains("<th>b | c</th>"));
        assert!(html.contains("<td>2</td>"));
        assert!(html.contains("<li>one more</li>"));
        assert!(
            html.contains("<li>two\n<ul>\n<li>nested</li>\n</ul>\n</li>\n<li>three</li>"),
            "{html}"
        );
        assert!(html.contains("<pre><code>x &lt; y</code></pre>"));
    }

    #[test]
    fn headings_get_github_anchors() {
        let html = to_html(
            "t",
            "## How it runs\n\n### Rack-force ESO (`rack_observer.rs`)\n\n## How it runs\n",
        );
        assert!(html.contains("<h2 id=\"how-it-runs\">"), "{html}");
        assert!(
            html.contains("<h3 id=\"rack-force-eso-rack_observerrs\">"),
            "{html}"
        );
        assert!(html.contains("<h2 id=\"how-it-runs-1\">"), "{html}");
    }
}
