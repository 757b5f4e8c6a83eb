//! Reports of an experiment: GitHub-markdown tables and a self-contained HTML page with the
//! figures inlined.

use std::fmt::Write as _;

/// A GitHub-markdown table: `header` then `rows`, columns padded to a common width. Rows shorter
/// than the widest row are padded with empty cells; `|` in a cell is escaped and line breaks
/// become spaces.
pub fn markdown_table(header: &[String], rows: &[Vec<String>]) -> String {
    let columns = rows.iter().map(Vec::len).chain([header.len()]).max().unwrap_or(0);
    if columns == 0 {
        return String::new();
    }
    let clean = |cell: &str| cell.replace('|', "\\|").replace(['\r', '\n'], " ");
    let lines: Vec<Vec<String>> = std::iter::once(header)
        .chain(rows.iter().map(Vec::as_slice))
        .map(|row| (0..columns).map(|c| row.get(c).map_or_else(String::new, |cell| clean(cell))).collect())
        .collect();
    let widths: Vec<usize> =
        (0..columns).map(|c| lines.iter().map(|line| line[c].chars().count()).max().unwrap_or(0).max(3)).collect();
    let mut out = String::new();
    let mut push_line = |cells: &[String]| {
        out.push('|');
        for (cell, width) in cells.iter().zip(&widths) {
            let pad = width - cell.chars().count();
            let _ = write!(out, " {cell}{} |", " ".repeat(pad));
        }
        out.push('\n');
    };
    push_line(&lines[0]);
    push_line(&widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>());
    for line in &lines[1..] {
        push_line(line);
    }
    out
}

/// Escapes the HTML special characters `& < > " '`.
pub fn escape_html(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            other => out.push(other),
        }
    }
    out
}

/// A table of the report: heading, header cells, rows of cells.
pub type Table = (String, Vec<String>, Vec<Vec<String>>);

/// Self-contained HTML: title, a `<pre>` with the command line and the machine's core count,
/// the tables as HTML tables, the SVG figures inlined (not linked) with their captions.
///
/// Every text is escaped; the SVG texts are inserted as markup (an XML declaration or doctype
/// before the `<svg>` element is dropped, since it is not allowed inside HTML).
pub fn html_report(title: &str, command: &str, cores: usize, tables: &[Table], svgs: &[(String, String)]) -> String {
    let title = escape_html(title);
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n\
         <style>\n{STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<pre>command: {}\ncores: {cores}</pre>\n",
        escape_html(command)
    );
    for (heading, header, rows) in tables {
        let _ = writeln!(html, "<h2>{}</h2>\n<table>\n<thead>\n<tr>", escape_html(heading));
        for cell in header {
            let _ = write!(html, "<th>{}</th>", escape_html(cell));
        }
        html.push_str("</tr>\n</thead>\n<tbody>\n");
        for row in rows {
            html.push_str("<tr>");
            for cell in row {
                let _ = write!(html, "<td>{}</td>", escape_html(cell));
            }
            html.push_str("</tr>\n");
        }
        html.push_str("</tbody>\n</table>\n");
    }
    for (caption, svg) in svgs {
        let _ = write!(
            html,
            "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>\n",
            svg_element(svg),
            escape_html(caption)
        );
    }
    html.push_str("</body>\n</html>\n");
    html
}

const STYLE: &str = "body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em; }\n\
pre { background: #f4f4f4; padding: 0.6em; overflow-x: auto; }\n\
table { border-collapse: collapse; margin-bottom: 1.5em; }\n\
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }\n\
th:first-child, td:first-child { text-align: left; }\n\
figure { margin: 1.5em 0; }\n\
figure svg { max-width: 100%; height: auto; }\n";

/// The SVG text from its `<svg` element on (drops an XML declaration, comments or a doctype).
fn svg_element(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |start| &svg[start..]).trim_end()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(cells: &[&str]) -> Vec<String> {
        cells.iter().map(|c| (*c).to_owned()).collect()
    }

    #[test]
    fn markdown_table_two_by_two() {
        let table =
            markdown_table(&strings(&["method", "RMS"]), &[strings(&["random", "0.52"]), strings(&["as-fl", "0.3"])]);
        assert_eq!(table, "| method | RMS  |\n| ------ | ---- |\n| random | 0.52 |\n| as-fl  | 0.3  |\n");
    }

    #[test]
    fn markdown_table_pads_ragged_rows_and_escapes_pipes() {
        let table = markdown_table(&strings(&["a"]), &[strings(&["x|y", "z"]), vec![]]);
        assert_eq!(table, "| a    |     |\n| ---- | --- |\n| x\\|y | z   |\n|      |     |\n");
        assert_eq!(markdown_table(&[], &[]), "");
    }

    #[test]
    fn html_report_escapes_and_inlines() {
        let tables = vec![("RMS <e_f>".to_owned(), strings(&["method", "p"]), vec![strings(&["as & as-fl", "<1e-4"])])];
        let svg = "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><text>x</text></svg>\n";
        let html = html_report(
            "Case <A>",
            "flatsense run --out \"r\"",
            2,
            &tables,
            &[("Fig. 1 <a>".to_owned(), svg.to_owned())],
        );
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(html.contains("<title>Case &lt;A&gt;</title>"));
        assert!(html.contains("<pre>command: flatsense run --out &quot;r&quot;\ncores: 2</pre>"));
        assert!(html.contains("<h2>RMS &lt;e_f&gt;</h2>"));
        assert!(html.contains("<td>as &amp; as-fl</td><td>&lt;1e-4</td>"));
        assert!(html.contains("<th>method</th><th>p</th>"));
        assert!(html.contains("<figure>\n<svg xmlns=\"http://www.w3.org/2000/svg\"><text>x</text></svg>\n"));
        assert!(html.contains("<figcaption>Fig. 1 &lt;a&gt;</figcaption>"));
        assert!(!html.contains("<?xml"));
        assert!(!html.contains("<A>") && !html.contains("<e_f>") && !html.contains("<1e-4"));
        assert!(html.trim_end().ends_with("</html>"));
    }

    #[test]
    fn escape_html_all_specials() {
        assert_eq!(escape_html("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
    }
}
