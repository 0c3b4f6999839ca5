//! The HTML report read back as a user reads it: a table found by a column's heading,
//! and a cell found by its row's first cell and its column.

/// The cells (header and data) of the first table with a header cell `header`, row by row,
/// as text.
pub fn table_with(html: &str, header: &str) -> Vec<Vec<String>> {
    let at = html
        .find(&format!("<th>{header}</th>"))
        .unwrap_or_else(|| panic!("no table with a column '{header}'"));
    let start = html[..at].rfind("<table>").unwrap();
    let end = at + html[at..].find("</table>").unwrap();
    html[start..end]
        .split("</tr>")
        .filter(|r| r.contains("<t"))
        .map(|r| {
            // Each cell: from the end of its opening tag (which may carry a style) to
            // its closing tag.
            let mut cells = Vec::new();
            let mut rest = r;
            while let Some(i) = rest.find("<td").or_else(|| rest.find("<th")) {
                let open = i + rest[i..].find('>').unwrap() + 1;
                let close = open + rest[open..].find("</t").unwrap();
                cells.push(rest[open..close].replace("&amp;", "&"));
                rest = &rest[close..];
            }
            cells
        })
        .collect()
}

/// The row of `rows` whose first cell is `first`, and the cell in column `column`.
pub fn cell<'a>(rows: &'a [Vec<String>], first: &str, column: &str) -> &'a str {
    let k = rows[0]
        .iter()
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("no column '{column}' in {:?}", rows[0]));
    let row = rows
        .iter()
        .find(|r| r[0] == first)
        .unwrap_or_else(|| panic!("no row '{first}' in {rows:?}"));
    &row[k]
}
