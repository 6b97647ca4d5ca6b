//! Text fields of the study's CSV files (`runs.csv`, `table.csv`, `events.csv`,
//! `presets.csv`): written so that any CSV reader gets them back and no spreadsheet runs them.

/// First characters that make a spreadsheet read a cell as a formula.
const FORMULA_START: [char; 6] = ['=', '+', '-', '@', '\t', '\r'];

/// A text field of the tables, written so that any CSV reader gets it back and no spreadsheet
/// runs it: a text that a spreadsheet would take for a formula (starting with `=`, `+`, `-`,
/// `@`, a tab or a carriage return, and not a number) or that starts with `'` gets a leading
/// `'` (the spreadsheets' mark for text, [`read_field`] removes it); a field with a comma,
/// a quote or a line break is quoted.
///
/// ```
/// use pacc_runner::study::csv::{field, read_field};
/// assert_eq!(field("-A1-B1"), "\"'-A1-B1\"");
/// assert_eq!(field("-0.25"), "-0.25"); // a number stays a number
/// assert_eq!(field("a,b"), "\"a,b\"");
/// for text in ["-A1-B1", "=1+1", "'quoted", "plain", "a \"b\", c", "@x", "\tx", "-0.25", ""] {
///     assert_eq!(read_field(&field(text)), text);
/// }
/// ```
pub fn field(text: &str) -> String {
    let formula = text.starts_with(FORMULA_START) && text.trim().parse::<f64>().is_err();
    let guarded = formula || text.starts_with('\'');
    let text = if guarded {
        format!("'{text}")
    } else {
        text.to_string()
    };
    if guarded || text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// The text of one field written by [`field`] (quotes and the text mark removed).
pub fn read_field(raw: &str) -> String {
    let text = match raw.strip_prefix('"').and_then(|r| r.strip_suffix('"')) {
        Some(inner) => inner.replace("\"\"", "\""),
        None => raw.to_string(),
    };
    match text.strip_prefix('\'') {
        Some(rest) => rest.to_string(),
        None => text,
    }
}
