//! Text that goes into the engine's tables, escaped in one place: CSV fields (RFC 4180 quoting)
//! and Markdown table cells. Labels that a config can spell (names of scenarios, stages, cells,
//! partitions, points, reward terms) are refused at load unless they are plain
//! (`partition::check_label`), so these guard the free text that remains: file paths, the
//! controller's description.

/// A CSV field, quoted when it holds a comma, a quote or a line break (quotes doubled).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Text for a Markdown table cell: `|` escaped, line breaks as spaces.
pub fn markdown_cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_and_cells_are_escaped() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(markdown_cell("a|b\nc"), "a\\|b c");
    }
}
