//! The report's model and its two renderings: a list of [`Block`]s (headings, paragraphs,
//! lists, tables, figures, code), written as Markdown and as HTML.
//!
//! Text is Markdown in both: `code` and **bold** inline, turned into HTML by [`inline`].

use std::fmt::Write;

/// One piece of the report.
pub enum Block {
    /// A section's heading.
    Heading(String),
    /// A paragraph.
    Para(String),
    /// A bulleted list, an item a line.
    List(Vec<String>),
    /// A table: its header and its rows.
    Table {
        /// The column headings.
        head: Vec<String>,
        /// The rows, a cell a column.
        rows: Vec<Vec<String>>,
    },
    /// A figure: its files, its caption and its SVG, inlined in the HTML.
    Figure {
        /// The SVG file's name.
        svg: String,
        /// The PNG file's name.
        png: String,
        /// The caption.
        caption: String,
        /// The SVG itself.
        inline: String,
    },
    /// A shell command.
    Code(String),
}

/// A table with the headings `head`.
pub fn table(head: &[&str], rows: Vec<Vec<String>>) -> Block {
    Block::Table {
        head: head.iter().map(|h| h.to_string()).collect(),
        rows,
    }
}

/// The blocks as Markdown.
pub fn markdown(blocks: &[Block]) -> String {
    let mut s = String::new();
    for b in blocks {
        match b {
            Block::Heading(t) => {
                let _ = writeln!(s, "## {t}\n");
            }
            Block::Para(t) => {
                let _ = writeln!(s, "{t}\n");
            }
            Block::List(items) => {
                for item in items {
                    let _ = writeln!(s, "- {item}");
                }
                s.push('\n');
            }
            Block::Table { head, rows } => {
                let _ = writeln!(s, "| {} |", head.join(" | "));
                let _ = writeln!(s, "|{}", "---|".repeat(head.len()));
                for r in rows {
                    let _ = writeln!(s, "| {} |", r.join(" | "));
                }
                s.push('\n');
            }
            Block::Figure {
                svg, png, caption, ..
            } => {
                let _ = writeln!(
                    s,
                    "![{caption}]({svg})\n\n*{caption}* (also [{png}]({png}))\n"
                );
            }
            Block::Code(t) => {
                let _ = writeln!(s, "```sh\n{t}\n```\n");
            }
        }
    }
    s
}

fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Markdown's inline `code` and **bold** as HTML, the rest escaped.
fn inline(t: &str) -> String {
    let mut out = String::new();
    for (i, part) in escape(t).split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{part}</code>");
        } else {
            for (j, p) in part.split("**").enumerate() {
                if j % 2 == 1 {
                    let _ = write!(out, "<strong>{p}</strong>");
                } else {
                    out.push_str(p);
                }
            }
        }
    }
    out
}

/// The blocks as a whole HTML page titled `title`.
pub fn html(title: &str, blocks: &[Block]) -> String {
    let mut s = format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;line-height:1.4}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:.2em .6em;text-align:left}}img,figure svg{{max-width:100%;height:auto}}pre{{background:#f4f4f4;padding:.6em}}</style></head><body>\n<h1>{}</h1>\n",
        escape(title),
        escape(title)
    );
    for b in blocks {
        html_block(&mut s, b);
    }
    s.push_str("</body></html>\n");
    s
}

fn html_block(s: &mut String, b: &Block) {
    match b {
        Block::Heading(t) => {
            let _ = writeln!(s, "<h2>{}</h2>", inline(t));
        }
        Block::Para(t) => {
            let _ = writeln!(s, "<p>{}</p>", inline(t));
        }
        Block::List(items) => {
            s.push_str("<ul>\n");
            for item in items {
                let _ = writeln!(s, "<li>{}</li>", inline(item));
            }
            s.push_str("</ul>\n");
        }
        Block::Table { head, rows } => {
            s.push_str("<table><tr>");
            for h in head {
                let _ = write!(s, "<th>{}</th>", inline(h));
            }
            s.push_str("</tr>\n");
            for r in rows {
                s.push_str("<tr>");
                for c in r {
                    let _ = write!(s, "<td>{}</td>", inline(c));
                }
                s.push_str("</tr>\n");
            }
            s.push_str("</table>\n");
        }
        Block::Figure {
            png,
            caption,
            inline: figure,
            ..
        } => {
            let _ = writeln!(
                s,
                "<figure>{figure}<figcaption>{c} (also <a href=\"{png}\">{png}</a>)</figcaption></figure>",
                c = inline(caption)
            );
        }
        Block::Code(t) => {
            let _ = writeln!(s, "<pre><code>{}</code></pre>", escape(t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_s_code_and_bold_become_html_and_the_rest_is_escaped() {
        assert_eq!(
            inline("a `x<y` **b** & c"),
            "a <code>x&lt;y</code> <strong>b</strong> &amp; c"
        );
    }

    #[test]
    fn both_renderings_say_the_same() {
        let blocks = [
            Block::Heading("H".into()),
            table(&["a", "b"], vec![vec!["1".into(), "2".into()]]),
            Block::List(vec!["x".into(), "**y**".into()]),
        ];
        assert_eq!(
            markdown(&blocks),
            "## H\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n- x\n- **y**\n\n"
        );
        let page = html("T", &blocks);
        assert!(page.contains("<h2>H</h2>\n<table><tr><th>a</th><th>b</th></tr>"));
        assert!(page.contains("<ul>\n<li>x</li>\n<li><strong>y</strong></li>\n</ul>"));
    }
}
