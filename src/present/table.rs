//! A table as every front end shows it: columns with their name and unit, rows of cells
//! that carry their own unit and digits, so that the summary pads them, the report puts
//! them in `<td>`s and the window in a grid, and none of them formats a number itself. A
//! leaf beside `units`.

use super::units::{Number, Unit};

/// A column: its name, a shorter one for a narrow layout (the window's side panel, the
/// summary's fixed widths), and the unit of its numbers when they share one.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub short: Option<&'static str>,
    pub unit: Option<Unit>,
}

impl Column {
    pub fn new(name: impl Into<String>, unit: Option<Unit>) -> Self {
        Self {
            name: name.into(),
            short: None,
            unit,
        }
    }

    pub fn short(self, short: &'static str) -> Self {
        Self {
            short: Some(short),
            ..self
        }
    }

    /// `max position (µm)`; the name alone without a unit.
    pub fn heading(&self) -> String {
        with_unit(&self.name, self.unit)
    }

    /// The short name with the unit: `max pos (µm)`.
    pub fn short_heading(&self) -> String {
        with_unit(self.short_name(), self.unit)
    }

    /// The short name, or the name, without the unit.
    pub fn short_name(&self) -> &str {
        self.short.unwrap_or(&self.name)
    }

    /// The unit's symbol in brackets, `(µm)`, or nothing.
    pub fn unit_heading(&self) -> String {
        match self.unit {
            Some(u) if !u.symbol.is_empty() => format!("({})", u.symbol),
            _ => String::new(),
        }
    }
}

fn with_unit(name: &str, unit: Option<Unit>) -> String {
    match unit {
        Some(u) if !u.symbol.is_empty() => format!("{name} ({})", u.symbol),
        _ => name.to_string(),
    }
}

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// No such quantity: a point measurement has no angle (docs/FORMATS.md: blank in tables).
    Blank,
    Text(String),
    Number(Number),
    /// A value and its standard deviation, `1.23 ± 0.04`, to the σ's precision.
    PlusMinus(Number, Number),
}

impl Cell {
    /// The cell's text without the unit (the column's heading has it).
    pub fn text(&self) -> String {
        match self {
            Cell::Blank => String::new(),
            Cell::Text(t) => t.clone(),
            Cell::Number(n) => n.text(),
            Cell::PlusMinus(v, s) => format!("{} ± {}", v.text(), s.text()),
        }
    }

    /// The cell's text with its unit, for a layout without unit headings.
    pub fn with_unit(&self) -> String {
        match self {
            Cell::Number(n) => n.with_unit(),
            Cell::PlusMinus(v, s) if !v.unit.symbol.is_empty() => {
                format!("{} ± {} {}", v.text(), s.text(), v.unit.symbol)
            }
            other => other.text(),
        }
    }

    /// The number in the cell, if it holds one.
    pub fn number(&self) -> Option<&Number> {
        match self {
            Cell::Number(n) | Cell::PlusMinus(n, _) => Some(n),
            _ => None,
        }
    }
}

/// A row: its label (the first column), a detail a roomy layout adds to it, whether it is
/// marked (a leg scale beyond 3σ, the chosen model), and its cells after the label.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub label: String,
    pub detail: Option<String>,
    pub flagged: bool,
    pub cells: Vec<Cell>,
}

impl Row {
    pub fn new(label: impl Into<String>, cells: Vec<Cell>) -> Self {
        Self {
            label: label.into(),
            detail: None,
            flagged: false,
            cells,
        }
    }

    /// The label with its detail: `cross-validated, held out (4 folds)`.
    pub fn full_label(&self) -> String {
        match &self.detail {
            Some(d) => format!("{}, {d}", self.label),
            None => self.label.clone(),
        }
    }
}

/// Columns (the first for the rows' labels) and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub columns: Vec<Column>,
    pub rows: Vec<Row>,
}

impl Table {
    /// The row labelled `label`.
    pub fn row(&self, label: &str) -> Option<&Row> {
        self.rows.iter().find(|r| r.label == label)
    }

    /// The index among a row's cells of the column named `name` (the label column has none).
    pub fn cell_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().skip(1).position(|c| c.name == name)
    }

    /// The cell of row `label` in column `name`.
    pub fn cell(&self, label: &str, name: &str) -> Option<&Cell> {
        self.row(label)?.cells.get(self.cell_index(name)?)
    }
    /// The table with each column under its short name, for a layout that says the long
    /// one elsewhere (the report's paragraph above its table, the window's narrow panel).
    pub fn short_names(&self) -> Table {
        Table {
            columns: self
                .columns
                .iter()
                .map(|c| Column::new(c.short_name(), c.unit))
                .collect(),
            rows: self.rows.clone(),
        }
    }

    /// The table with only the columns named in `names` (the label column always), in
    /// the table's order: a front end that shows less takes its columns from the same table.
    pub fn only(&self, names: &[&str]) -> Table {
        let keep: Vec<usize> = (1..self.columns.len())
            .filter(|&k| names.contains(&self.columns[k].name.as_str()))
            .collect();
        Table {
            columns: std::iter::once(self.columns[0].clone())
                .chain(keep.iter().map(|&k| self.columns[k].clone()))
                .collect(),
            rows: self
                .rows
                .iter()
                .map(|r| Row {
                    cells: keep
                        .iter()
                        .filter_map(|&k| r.cells.get(k - 1).cloned())
                        .collect(),
                    ..r.clone()
                })
                .collect(),
        }
    }
}
