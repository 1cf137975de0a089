//! Markdown tables made from one list of columns, each a heading with the way its cell is
//! written, so that a column shown on some condition cannot lose its heading or its cells.

/// One column of a table of `R`s.
pub struct Column<'a, R> {
    head: &'static str,
    cell: Box<dyn Fn(&R) -> String + 'a>,
}

/// A column headed `head` whose cell for a row is `cell(row)`.
pub fn column<'a, R>(head: &'static str, cell: impl Fn(&R) -> String + 'a) -> Column<'a, R> {
    Column {
        head,
        cell: Box::new(cell),
    }
}

/// The header line, the rule and one line per row.
pub fn table<R>(columns: &[Column<'_, R>], rows: &[R]) -> String {
    let heads: Vec<&str> = columns.iter().map(|c| c.head).collect();
    let mut out = format!("| {} |\n|{}\n", heads.join(" | "), "---|".repeat(columns.len()));
    for row in rows {
        let cells: Vec<String> = columns.iter().map(|c| (c.cell)(row)).collect();
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heads_and_cells_come_from_one_list() {
        let mut columns = vec![column("n", |x: &i32| x.to_string())];
        if true {
            columns.push(column("square", |x: &i32| (x * x).to_string()));
        }
        assert_eq!(
            table(&columns, &[2, 3]),
            "| n | square |\n|---|---|\n| 2 | 4 |\n| 3 | 9 |\n"
        );
    }
}
