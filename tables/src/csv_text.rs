//! Reading the small CSV inputs of the programs (a measured rail roughness, a wheel profile)
//! with the `csv` crate, keeping the line numbers of the source for error messages.
//!
//! The `csv` reader skips blank lines itself but then reports the record positions of the text
//! it was given, blank lines not counted; so [`csv_records`] first drops the blank and comment
//! lines, remembering the source line of each kept one, and maps the reader's positions back.

/// One CSV record and the source line it starts on.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvRecord {
    /// 1-based line in the source text.
    pub line: usize,
    /// The fields, trimmed (quotes honoured: `"a,b"` is one field).
    pub fields: csv::StringRecord,
}

impl CsvRecord {
    /// The fields joined by commas (the record as written, less its spaces), for messages.
    pub fn joined(&self) -> String {
        self.fields.iter().collect::<Vec<_>>().join(",")
    }
}

/// A record the `csv` reader refused, at a source line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct CsvLineError {
    /// 1-based line in the source text.
    pub line: usize,
    /// The reader's message.
    pub message: String,
}

/// The records of CSV `text`, each with its source line: blank lines and lines starting with
/// `#` (after any indentation) are skipped, fields are trimmed, and records may have any number
/// of fields (the caller checks them). A quoted field spanning lines may not contain a blank or
/// comment line.
pub fn csv_records(text: &str) -> impl Iterator<Item = Result<CsvRecord, CsvLineError>> {
    let (mut kept, mut source_line) = (String::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if !t.is_empty() && !t.starts_with('#') {
            kept.push_str(line);
            kept.push('\n');
            source_line.push(i + 1);
        }
    }
    let line_of = move |p: Option<&csv::Position>| {
        p.and_then(|p| source_line.get((p.line() as usize).checked_sub(1)?))
            .copied()
            .unwrap_or(0)
    };
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(std::io::Cursor::new(kept.into_bytes()))
        .into_records()
        .map(move |record| match record {
            Ok(fields) => Ok(CsvRecord {
                line: line_of(fields.position()),
                fields,
            }),
            Err(e) => Err(CsvLineError {
                line: line_of(e.position()),
                message: e.to_string(),
            }),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines_and_fields(text: &str) -> Vec<(usize, Vec<String>)> {
        csv_records(text)
            .map(|r| {
                let r = r.unwrap();
                (r.line, r.fields.iter().map(String::from).collect())
            })
            .collect()
    }

    /// Blank lines, comments (indented or not) and CRLF line ends keep the source line
    /// numbers (which the bare `csv` reader loses at blank lines); fields are trimmed.
    #[test]
    fn records_carry_their_source_line() {
        let text = "# head\nx_m, r_m\n\n  # note\n1 ,2\r\n\r\n3,4,5\n\"a,b\",c\n";
        let got = lines_and_fields(text);
        let want: Vec<(usize, Vec<String>)> = vec![
            (2, vec!["x_m".into(), "r_m".into()]),
            (5, vec!["1".into(), "2".into()]),
            (7, vec!["3".into(), "4".into(), "5".into()]),
            (8, vec!["a,b".into(), "c".into()]),
        ];
        assert_eq!(got, want);
        assert!(csv_records("\n# only a comment\n").next().is_none());
    }

    /// A quoted field spanning lines is one record, at the line it starts on.
    #[test]
    fn a_quoted_field_over_two_lines_is_one_record() {
        let got = lines_and_fields("a\n\"x\ny\",z\nb\n");
        assert_eq!(got[1], (2, vec!["x\ny".into(), "z".into()]));
        assert_eq!(got[2].0, 4);
    }
}
