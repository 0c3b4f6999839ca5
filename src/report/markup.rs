//! The page's markup, shared by its sections: the stylesheet and colours, tables (a
//! `present::Table` or rows of text), paragraphs. A leaf beside `svg`: the sections use it,
//! it uses none of them.

use std::fmt::Write as _;

use super::svg::esc;
use crate::present::{Paragraph, SeriesKind, Table};

pub const STYLE: &str = "body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:980px;margin:24px auto;padding:0 16px;color:#222}\
h1{font-size:24px;margin-bottom:4px}h2{font-size:19px;margin-top:32px;border-bottom:1px solid #ddd;padding-bottom:4px}\
table{border-collapse:collapse;margin:8px 0;font-size:13px}td,th{border:1px solid #ddd;padding:3px 8px;text-align:right}\
th{background:#f4f4f4}td:first-child,th:first-child{text-align:left}.note{color:#666;font-size:13px}\
.big{font-size:20px;font-weight:bold}.card{display:inline-block;border:1px solid #ddd;border-radius:6px;padding:8px 14px;margin:4px 8px 4px 0}\
svg{max-width:100%;height:auto;margin:6px 0}";

pub const BEFORE: &str = "#e08c3c";
pub const AFTER: &str = "#3a9bd5";
pub const HELD_OUT: &str = "#8e6bbf";

/// A chart series' colour.
pub fn colour(kind: SeriesKind) -> &'static str {
    match kind {
        SeriesKind::Before => BEFORE,
        SeriesKind::After => AFTER,
        SeriesKind::HeldOut => HELD_OUT,
    }
}

/// A table of text: headings, then rows (flagged, cells). A flagged row is highlighted and
/// the `text` columns (sentences, not numbers) are aligned left.
pub fn text_table(out: &mut String, head: &[String], rows: &[(bool, Vec<String>)], text: &[usize]) {
    out.push_str("<table><tr>");
    for h in head {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr>");
    for (flag, r) in rows {
        // Inline, so that pages without a flagged row keep the stylesheet they had.
        out.push_str(if *flag {
            "<tr style=\"background:#fde2e1;font-weight:bold\">"
        } else {
            "<tr>"
        });
        for (k, c) in r.iter().enumerate() {
            if text.contains(&k) {
                let _ = write!(out, "<td style=\"text-align:left\">{}</td>", esc(c));
            } else {
                let _ = write!(out, "<td>{}</td>", esc(c));
            }
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>");
}

/// A table of plain rows (no flags, numbers aligned right).
pub fn plain_table(out: &mut String, head: &[&str], rows: &[Vec<String>]) {
    let head: Vec<String> = head.iter().map(|h| h.to_string()).collect();
    let rows: Vec<(bool, Vec<String>)> = rows.iter().map(|r| (false, r.clone())).collect();
    text_table(out, &head, &rows, &[]);
}

/// A presentation table: headings with their units, each row's label (with its detail)
/// and cells.
pub fn table(out: &mut String, t: &Table, text: &[usize]) {
    let head: Vec<String> = t.columns.iter().map(|c| c.heading()).collect();
    let rows: Vec<(bool, Vec<String>)> = t
        .rows
        .iter()
        .map(|r| {
            let mut cells = vec![r.full_label()];
            cells.extend(r.cells.iter().map(|c| c.text()));
            (r.flagged, cells)
        })
        .collect();
    text_table(out, &head, &rows, text);
}

/// `<p>` with the text, its lead in bold.
pub fn paragraph(out: &mut String, p: &Paragraph) {
    match &p.strong {
        Some(b) => {
            let _ = write!(out, "<p><b>{}</b>{}</p>", esc(b), esc(&p.text));
        }
        None => {
            let _ = write!(out, "<p>{}</p>", esc(&p.text));
        }
    }
}

/// `<p>` with the text.
pub fn p(out: &mut String, text: &str) {
    let _ = write!(out, "<p>{}</p>", esc(text));
}

/// `<p class="note">` with the text.
pub fn note(out: &mut String, text: &str) {
    let _ = write!(out, "<p class=\"note\">{}</p>", esc(text));
}
