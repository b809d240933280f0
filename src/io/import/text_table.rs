//! Delimited text exports, read a line at a time (Motive CSV, Qualisys TSV,
//! Nexus CSV, a robot's CSV log): each line with its number, its cells split
//! by the file's delimiter, numbers parsed with the line and column that held
//! them. A file is never held whole: a 2 GB export streams through one line's
//! buffer, or, for the long data of a Motive take, through a block of lines
//! parsed on every core ([`TextLines::parse_rest`]).

use std::io::BufRead;

use serde::Serialize;

use super::capture::LabelError;

/// How a text export separates its cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Delimiter {
    Comma,
    Tab,
    /// Runs of spaces (UR's RTDE recorder).
    Space,
}

impl Delimiter {
    /// A header line's delimiter: a tab if it has one, else a comma, else blanks.
    pub fn detect(line: &str) -> Self {
        if line.contains('\t') {
            Self::Tab
        } else if line.contains(',') {
            Self::Comma
        } else {
            Self::Space
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Comma => "comma",
            Self::Tab => "tab",
            Self::Space => "space",
        }
    }
}

/// What is wrong with a text export; lines and columns are 1-based, as an
/// editor shows them.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TextProblem {
    #[error("cannot read line {line}: {message}")]
    Read { line: usize, message: String },
    #[error("line {line} is not UTF-8 text")]
    NotUtf8 { line: usize },
    #[error("the header is cut short: the file ends before its {expected}")]
    HeaderCutShort { expected: &'static str },
    #[error("format version {found:?} is not one this reader knows ({supported})")]
    UnknownVersion {
        found: String,
        supported: &'static str,
    },
    #[error("the header has no {key}")]
    MissingKey { key: &'static str },
    #[error("header {key} is {text:?}: {expected}")]
    HeaderValue {
        key: &'static str,
        text: String,
        expected: &'static str,
    },
    #[error("length unit {0:?} is not one of mm, cm, m")]
    Units(String),
    #[error("line {line}: column {name:?} appears twice")]
    DuplicateColumn { line: usize, name: String },
    #[error("line {line}, column {column}: {text:?} is not a number")]
    NotANumber {
        line: usize,
        column: usize,
        text: String,
    },
    #[error("line {line}, column {column}: {what} is empty")]
    Empty {
        line: usize,
        column: usize,
        what: &'static str,
    },
    #[error("line {line}: {cells} cells, but the header names {needed} columns")]
    ShortRow {
        line: usize,
        cells: usize,
        needed: usize,
    },
    #[error("line {line}: time {time_s} s does not come after the previous row's {previous_s} s")]
    TimeNotIncreasing {
        line: usize,
        time_s: f64,
        previous_s: f64,
    },
    #[error("no data rows after the header")]
    NoRows,
    #[error("the header says {expected} frames, the file has {found} (cut short?)")]
    FrameCount { expected: usize, found: usize },
    #[error(transparent)]
    Label(#[from] LabelError),
    #[error(
        "no rigid body {wanted:?}; the file's bodies: {}",
        names_or_none(bodies)
    )]
    UnknownBody { wanted: String, bodies: Vec<String> },
    #[error(
        "rigid body {body:?} has no orientation as a quaternion or a rotation matrix, so a tool offset cannot be turned into its frame{hint}"
    )]
    NoOrientation { body: String, hint: &'static str },
    #[error("no column {wanted:?}; the file's columns: {}", names_or_none(columns))]
    UnknownColumn {
        wanted: String,
        columns: Vec<String>,
    },
    #[error("{what}: {detail}")]
    Option { what: &'static str, detail: String },
}

fn names_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_owned()
    } else {
        names.join(", ")
    }
}

/// A text export's lines, one at a time.
pub struct TextLines<R> {
    reader: R,
    bytes: Vec<u8>,
    cells: Cells,
    number: usize,
}

/// One line split into cells.
pub struct Row<'a> {
    /// 1-based.
    pub number: usize,
    pub text: &'a str,
    bounds: &'a [(usize, usize)],
    /// Every cell's number when the line is [plain](Cells::split).
    numbers: Option<&'a [f64]>,
}

/// A line's cells: their byte ranges and, for a plain line, their numbers.
#[derive(Default)]
struct Cells {
    bounds: Vec<(usize, usize)>,
    numbers: Vec<f64>,
    plain: bool,
}

impl Cells {
    /// Splits `text` by `delimiter`. A comma or tab line whose every cell is
    /// empty or a plain decimal ([`short_decimal`]'s) is read in one pass,
    /// its numbers with it (NaN an empty cell); any other line is split by
    /// [`split_cells`] and its cells parsed when asked. Both give the same
    /// cells and the same numbers.
    fn split(&mut self, text: &str, delimiter: Delimiter) {
        self.plain = match delimiter {
            Delimiter::Comma => split_plain(text, b',', &mut self.bounds, &mut self.numbers),
            Delimiter::Tab => split_plain(text, b'\t', &mut self.bounds, &mut self.numbers),
            Delimiter::Space => false,
        };
        if !self.plain {
            split_cells(text, delimiter, &mut self.bounds);
        }
    }

    fn row<'a>(&'a self, number: usize, text: &'a str) -> Row<'a> {
        Row {
            number,
            text,
            bounds: &self.bounds,
            numbers: self.plain.then_some(self.numbers.as_slice()),
        }
    }
}

impl<R: BufRead> TextLines<R> {
    pub fn new(reader: R) -> Self {
        Self {
            reader,
            bytes: Vec::new(),
            cells: Cells::default(),
            number: 0,
        }
    }

    /// The number of the line read last (0 before the first).
    pub fn line_number(&self) -> usize {
        self.number
    }

    /// The next line split by `delimiter`; `None` at the end of the file.
    pub fn next_row(&mut self, delimiter: Delimiter) -> Result<Option<Row<'_>>, TextProblem> {
        Ok(self.next_row_by(|_| delimiter)?.map(|(_, row)| row))
    }

    /// The next line split by the delimiter it holds ([`Delimiter::detect`]).
    pub fn next_row_detected(&mut self) -> Result<Option<(Delimiter, Row<'_>)>, TextProblem> {
        self.next_row_by(Delimiter::detect)
    }

    fn next_row_by(
        &mut self,
        delimiter: impl FnOnce(&str) -> Delimiter,
    ) -> Result<Option<(Delimiter, Row<'_>)>, TextProblem> {
        self.bytes.clear();
        self.number += 1;
        let line = self.number;
        let read = self
            .reader
            .read_until(b'\n', &mut self.bytes)
            .map_err(|e| TextProblem::Read {
                line,
                message: e.to_string(),
            })?;
        if read == 0 {
            self.number -= 1;
            return Ok(None);
        }
        let text = line_text(line, &self.bytes)?;
        let delimiter = delimiter(text);
        self.cells.split(text, delimiter);
        Ok(Some((delimiter, self.cells.row(line, text))))
    }

    /// The rest of the file, each line split by `delimiter` and turned by
    /// `parse` into `width` numbers (`false` skips the line), a block of
    /// [`BLOCK_BYTES`] at a time, parsed on every core while this thread
    /// reads the next block and `accept` takes the one before, in file
    /// order with its line numbers. The first error in file order is
    /// returned, as a loop over [`Self::next_row`] would give it: the rows
    /// before a failing line are accepted first. The blocks and their
    /// numbers are this thread's, reused, so a long file costs no
    /// allocation per line.
    pub fn parse_rest(
        &mut self,
        delimiter: Delimiter,
        width: usize,
        parse: impl Fn(&Row<'_>, &mut [f64]) -> Result<bool, TextProblem> + Sync,
        mut accept: impl FnMut(usize, &[f64]) -> Result<(), TextProblem>,
    ) -> Result<(), TextProblem> {
        let width = width.max(1);
        let mut parsing = Block::default();
        let mut reading = Block::default();
        let mut accepting = Block::default();
        parsing.read(&mut self.reader, &mut self.number);
        loop {
            let mut accepted = Ok(());
            let more = parsing.read_error.is_none() && parsing.count > 0;
            rayon::in_place_scope(|scope| {
                if parsing.count > 0 {
                    let parsing = &mut parsing;
                    let parse = &parse;
                    scope.spawn(move |_| parsing.parse(delimiter, width, parse));
                }
                accepted = accepting.accept(width, &mut accept);
                if accepted.is_ok() && more {
                    reading.read(&mut self.reader, &mut self.number);
                } else {
                    reading.clear();
                }
            });
            accepted?;
            if parsing.count == 0 && parsing.read_error.is_none() {
                return Ok(());
            }
            // The parsed block is accepted next, the block read is parsed.
            std::mem::swap(&mut accepting, &mut parsing);
            std::mem::swap(&mut parsing, &mut reading);
        }
    }
}

/// A block of lines on its way through [`TextLines::parse_rest`]: its
/// text, where each line starts, each line's numbers and whether it was
/// kept, and its first failure (a line's error, or the read's after them).
#[derive(Default)]
struct Block {
    bytes: Vec<u8>,
    starts: Vec<usize>,
    first_line: usize,
    count: usize,
    values: Vec<f64>,
    kept: Vec<bool>,
    outcomes: Vec<Option<(usize, TextProblem)>>,
    read_error: Option<TextProblem>,
}

impl Block {
    fn clear(&mut self) {
        self.bytes.clear();
        self.starts.clear();
        self.count = 0;
        self.outcomes.clear();
        self.read_error = None;
    }

    /// About [`BLOCK_BYTES`] of whole lines from `reader`; `number` is the
    /// last line read before, and after.
    fn read(&mut self, reader: &mut impl BufRead, number: &mut usize) {
        self.clear();
        if self.bytes.capacity() == 0 {
            self.bytes.reserve(BLOCK_BYTES + (BLOCK_BYTES >> 3));
        }
        while self.bytes.len() < BLOCK_BYTES {
            let start = self.bytes.len();
            match reader.read_until(b'\n', &mut self.bytes) {
                Ok(0) => break,
                Ok(_) => self.starts.push(start),
                Err(e) => {
                    self.read_error = Some(TextProblem::Read {
                        line: *number + self.starts.len() + 1,
                        message: e.to_string(),
                    });
                    break;
                }
            }
        }
        self.first_line = *number + 1;
        self.count = self.starts.len();
        *number += self.count;
        self.starts.push(self.bytes.len());
    }

    /// Every line's numbers, [`CHUNK_LINES`] at a time on every core.
    fn parse(
        &mut self,
        delimiter: Delimiter,
        width: usize,
        parse: &(impl Fn(&Row<'_>, &mut [f64]) -> Result<bool, TextProblem> + Sync),
    ) {
        use rayon::prelude::*;
        let Self {
            bytes,
            starts,
            first_line,
            count,
            values,
            kept,
            outcomes,
            ..
        } = self;
        values.resize(*count * width, f64::NAN);
        kept.resize(*count, false);
        // Each chunk's first failure: its line's index in the block, the error.
        values
            .par_chunks_mut(CHUNK_LINES * width)
            .zip(kept.par_chunks_mut(CHUNK_LINES))
            .enumerate()
            .map(|(c, (values, kept))| {
                let mut cells = Cells::default();
                for (i, (out, keep)) in values.chunks_mut(width).zip(kept).enumerate() {
                    let at = c * CHUNK_LINES + i;
                    let number = *first_line + at;
                    let parsed =
                        line_text(number, &bytes[starts[at]..starts[at + 1]]).and_then(|text| {
                            cells.split(text, delimiter);
                            parse(&cells.row(number, text), out)
                        });
                    match parsed {
                        Ok(k) => *keep = k,
                        Err(e) => return Some((at, e)),
                    }
                }
                None
            })
            .collect_into_vec(outcomes);
    }

    /// The kept rows to `accept` in order, up to the first failure.
    fn accept(
        &mut self,
        width: usize,
        accept: &mut impl FnMut(usize, &[f64]) -> Result<(), TextProblem>,
    ) -> Result<(), TextProblem> {
        let failure = self.outcomes.iter_mut().find_map(Option::take);
        let end = failure.as_ref().map_or(self.count, |(at, _)| *at);
        for at in (0..end).filter(|&at| self.kept[at]) {
            accept(
                self.first_line + at,
                &self.values[at * width..(at + 1) * width],
            )?;
        }
        if let Some((_, e)) = failure {
            return Err(e);
        }
        self.read_error.take().map_or(Ok(()), Err)
    }
}

/// The text [`TextLines::parse_rest`] reads before handing a block to the
/// cores: small beside any result worth the cores (a 2-minute take of 40
/// markers is 1 MB of points), large beside one line.
pub const BLOCK_BYTES: usize = 256 << 10;

/// Lines a core takes at a time within a block.
const CHUNK_LINES: usize = 64;

/// Line `line`'s text: its bytes without the line break, and on the first
/// line without a byte-order mark (Excel's CSV).
fn line_text(line: usize, bytes: &[u8]) -> Result<&str, TextProblem> {
    let mut end = bytes.len();
    while end > 0 && matches!(bytes[end - 1], b'\n' | b'\r') {
        end -= 1;
    }
    let start = if line == 1 && bytes.starts_with(b"\xEF\xBB\xBF") {
        3
    } else {
        0
    };
    std::str::from_utf8(&bytes[start.min(end)..end]).map_err(|_| TextProblem::NotUtf8 { line })
}

/// The byte ranges of `line`'s cells, blanks and one pair of double quotes
/// around each removed; for [`Delimiter::Space`], the runs of non-blanks.
/// (Quoted cells holding the delimiter are not split specially: none of the
/// exports read here writes them in their data.)
fn split_cells(line: &str, delimiter: Delimiter, bounds: &mut Vec<(usize, usize)>) {
    bounds.clear();
    let bytes = line.as_bytes();
    let trimmed = |mut a: usize, mut b: usize| {
        while a < b && bytes[a].is_ascii_whitespace() {
            a += 1;
        }
        while b > a && bytes[b - 1].is_ascii_whitespace() {
            b -= 1;
        }
        if b - a >= 2 && bytes[a] == b'"' && bytes[b - 1] == b'"' {
            (a + 1, b - 1)
        } else {
            (a, b)
        }
    };
    match delimiter {
        Delimiter::Comma | Delimiter::Tab => {
            let byte = if delimiter == Delimiter::Comma {
                b','
            } else {
                b'\t'
            };
            let mut start = 0;
            for end in memchr::memchr_iter(byte, bytes) {
                bounds.push(trimmed(start, end));
                start = end + 1;
            }
            bounds.push(trimmed(start, bytes.len()));
        }
        Delimiter::Space => {
            let mut at = 0;
            while at < bytes.len() {
                while at < bytes.len() && bytes[at].is_ascii_whitespace() {
                    at += 1;
                }
                let start = at;
                while at < bytes.len() && !bytes[at].is_ascii_whitespace() {
                    at += 1;
                }
                if at > start {
                    bounds.push((start, at));
                }
            }
        }
    }
}

impl<'a> Row<'a> {
    /// Cells in the line.
    pub fn len(&self) -> usize {
        self.bounds.len()
    }

    /// No cells at all (a line of blanks split by [`Delimiter::Space`]).
    pub fn is_empty(&self) -> bool {
        self.bounds.is_empty()
    }

    /// A line of nothing but blanks and delimiters.
    pub fn is_blank(&self) -> bool {
        self.bounds.iter().all(|&(a, b)| a == b)
    }

    /// Cell `column` (0-based), empty past the end of the line.
    pub fn cell(&self, column: usize) -> &'a str {
        self.bounds
            .get(column)
            .map_or("", |&(a, b)| &self.text[a..b])
    }

    /// Every cell, in order.
    pub fn cells(&self) -> impl Iterator<Item = &'a str> + '_ {
        (0..self.len()).map(|i| self.cell(i))
    }

    /// Cell `column` as a number: `None` for an empty cell or a NaN (a gap,
    /// as exports write them); an error names the line and the column.
    pub fn number(&self, column: usize) -> Result<Option<f64>, TextProblem> {
        match self.numbers {
            Some(numbers) => Ok(numbers.get(column).copied().filter(|v| !v.is_nan())),
            None => parse_cell(self.cell(column), self.number, column),
        }
    }

    /// Cell `column` as a number that must be there (`what` names it).
    pub fn required(&self, column: usize, what: &'static str) -> Result<f64, TextProblem> {
        self.number(column)?.ok_or(TextProblem::Empty {
            line: self.number,
            column: column + 1,
            what,
        })
    }

    /// Three cells as a point, `None` when any is a gap.
    pub fn point(&self, [x, y, z]: [usize; 3]) -> Result<Option<[f64; 3]>, TextProblem> {
        Ok(match (self.number(x)?, self.number(y)?, self.number(z)?) {
            (Some(x), Some(y), Some(z)) => Some([x, y, z]),
            _ => None,
        })
    }
}

/// A cell's number: `None` for an empty cell or a NaN (a gap, as exports
/// write them); an error names the line and the (0-based here, 1-based in
/// the message) column.
pub fn parse_cell(text: &str, line: usize, column: usize) -> Result<Option<f64>, TextProblem> {
    if text.is_empty() {
        return Ok(None);
    }
    if let Some(v) = short_decimal(text.as_bytes()) {
        return Ok(Some(v));
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        Ok(v) if v.is_nan() => Ok(None),
        _ => Err(TextProblem::NotANumber {
            line,
            column: column + 1,
            text: text.to_owned(),
        }),
    }
}

/// Splits `line` by `delimiter` in one pass, parsing each cell as
/// [`short_decimal`] would (NaN for an empty cell) — `false`, with the
/// cells unfinished, at the first cell that is neither: a blank, a quote, a
/// word, an exponent, too many digits. The exports' data rows are such
/// lines; [`split_cells`] and [`parse_cell`] read the rest.
fn split_plain(
    line: &str,
    delimiter: u8,
    bounds: &mut Vec<(usize, usize)>,
    numbers: &mut Vec<f64>,
) -> bool {
    bounds.clear();
    numbers.clear();
    let bytes = line.as_bytes();
    let mut start = 0;
    loop {
        let (end, value) = scan_decimal(bytes, start);
        if end < bytes.len() && bytes[end] != delimiter {
            return false;
        }
        let value = match value {
            Some(v) => v,
            None if end == start => f64::NAN,
            None => return false,
        };
        bounds.push((start, end));
        numbers.push(value);
        if end == bytes.len() {
            return true;
        }
        start = end + 1;
    }
}

/// Powers of ten an `f64` holds exactly (10²² is the last: 5²² < 2⁵³).
const EXACT_POWERS_OF_TEN: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A plain decimal (`-123.456789`: a sign, digits, a point, digits; no
/// exponent) that is all of `text`, when [`scan_decimal`] reads it exactly;
/// anything else is `None` and is left to `str::parse`. The exports write
/// millions of such cells; this skips the general parser's set-up for each.
fn short_decimal(text: &[u8]) -> Option<f64> {
    match scan_decimal(text, 0) {
        (end, value) if end == text.len() => value,
        _ => None,
    }
}

/// The run of a sign, digits and one point from `bytes[start..]`: where it
/// ends, and its value when its digits, read as an integer m, satisfy
/// m ≤ 2⁵³ with k ≤ 22 of them after the point. m / 10ᵏ is then one
/// correctly rounded division of two exact `f64`s, so the correctly rounded
/// value, the same bits `str::parse` gives (Clinger 1990, "How to read
/// floating point numbers accurately", the fast path). `None` for no digit,
/// more than 19 (a u64 holds 19), or m or k too large.
#[inline]
fn scan_decimal(bytes: &[u8], start: usize) -> (usize, Option<f64>) {
    let mut at = start;
    let negative = match bytes.get(at) {
        Some(b'-') => {
            at += 1;
            true
        }
        Some(b'+') => {
            at += 1;
            false
        }
        _ => false,
    };
    let mut mantissa: u64 = 0;
    let mut digits = 0usize;
    let mut point = None;
    while let Some(&byte) = bytes.get(at) {
        let digit = byte.wrapping_sub(b'0');
        if digit <= 9 {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
            digits += 1;
        } else if byte == b'.' && point.is_none() {
            point = Some(digits);
        } else {
            break;
        }
        at += 1;
    }
    let scale = digits - point.unwrap_or(digits);
    if digits == 0 || digits > 19 || mantissa > 1 << 53 || scale >= EXACT_POWERS_OF_TEN.len() {
        return (at, None);
    }
    let magnitude = mantissa as f64 / EXACT_POWERS_OF_TEN[scale];
    (at, Some(if negative { -magnitude } else { magnitude }))
}

/// Times must increase from row to row.
pub fn check_time(line: usize, time_s: f64, previous_s: Option<f64>) -> Result<(), TextProblem> {
    match previous_s {
        Some(previous_s) if time_s <= previous_s => Err(TextProblem::TimeNotIncreasing {
            line,
            time_s,
            previous_s,
        }),
        _ => Ok(()),
    }
}

/// Names that appear twice among `names` (the first such, with the line).
pub fn check_unique<'n>(
    line: usize,
    names: impl IntoIterator<Item = &'n str>,
) -> Result<(), TextProblem> {
    let mut seen = std::collections::HashSet::new();
    for name in names {
        if !name.is_empty() && !seen.insert(name) {
            return Err(TextProblem::DuplicateColumn {
                line,
                name: name.to_owned(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{Delimiter, TextLines, TextProblem};

    fn rows(text: &str, delimiter: Delimiter) -> Vec<Vec<String>> {
        let mut lines = TextLines::new(text.as_bytes());
        let mut out = Vec::new();
        while let Some(row) = lines.next_row(delimiter).expect("reads") {
            out.push(row.cells().map(str::to_owned).collect());
        }
        out
    }

    #[test]
    fn cells_split_by_each_delimiter_with_gaps_kept() {
        assert_eq!(
            rows("\u{feff}a, b ,,\"c\"\r\n1,2\n", Delimiter::Comma),
            [vec!["a", "b", "", "c"], vec!["1", "2"]]
        );
        assert_eq!(rows("a\t\tb\n", Delimiter::Tab), [vec!["a", "", "b"]]);
        assert_eq!(
            rows("  t  x y\n1 2   3\n", Delimiter::Space),
            [vec!["t", "x", "y"], vec!["1", "2", "3"]]
        );
    }

    #[test]
    fn delimiters_are_detected_from_a_header_line() {
        assert_eq!(Delimiter::detect("a\tb,c"), Delimiter::Tab);
        assert_eq!(Delimiter::detect("a,b"), Delimiter::Comma);
        assert_eq!(Delimiter::detect("timestamp actual_q_0"), Delimiter::Space);
    }

    #[test]
    fn numbers_name_their_line_and_column() {
        let mut lines = TextLines::new("x\n1.5,,nan,abc,inf\n".as_bytes());
        lines.next_row(Delimiter::Comma).unwrap();
        let row = lines.next_row(Delimiter::Comma).unwrap().unwrap();
        assert_eq!(row.number(0), Ok(Some(1.5)));
        assert_eq!(row.number(1), Ok(None));
        assert_eq!(row.number(2), Ok(None));
        assert_eq!(
            row.number(3),
            Err(TextProblem::NotANumber {
                line: 2,
                column: 4,
                text: "abc".into()
            })
        );
        assert!(row.number(4).is_err(), "an infinite cell is refused");
        assert_eq!(row.number(9), Ok(None), "past the end is a gap");
        assert!(matches!(
            row.required(1, "the time"),
            Err(TextProblem::Empty {
                line: 2,
                column: 2,
                ..
            })
        ));
    }

    proptest::proptest! {
        /// The short path gives `str::parse`'s bits wherever it answers,
        /// and answers for the cells exports write (up to 16 digits).
        #[test]
        fn short_decimals_are_parsed_as_std_parses_them(
            text in r"[+-]?[0-9]{0,20}(\.[0-9]{0,25})?",
        ) {
            let std = text.parse::<f64>();
            match super::short_decimal(text.as_bytes()) {
                Some(v) => proptest::prop_assert_eq!(Ok(v.to_bits()), std.map(f64::to_bits)),
                None => {
                    let digits = text.bytes().filter(u8::is_ascii_digit).count();
                    let fraction = text.split('.').nth(1).map_or(0, str::len);
                    proptest::prop_assert!(
                        digits == 0 || digits > 15 || fraction > 22,
                        "{text:?} fell back to the general parser"
                    );
                }
            }
        }

        #[test]
        fn any_text_is_parsed_as_std_parses_it(text in r"\PC{0,24}") {
            if let Some(v) = super::short_decimal(text.as_bytes()) {
                proptest::prop_assert_eq!(text.parse::<f64>().map(f64::to_bits), Ok(v.to_bits()));
            }
        }
    }

    /// A cell as exports write them, or as they should not.
    fn any_cell() -> impl proptest::strategy::Strategy<Value = String> {
        proptest::prop_oneof![
            4 => r"[+-]?[0-9]{0,8}\.?[0-9]{0,8}",
            1 => r"[0-9]{14,22}(\.[0-9]{0,4})?",
            1 => r"\.[0-9]{20,24}",
            1 => r"( |\x22)?[0-9a-zE.+-]{0,6}( |\x22)?",
        ]
    }

    proptest::proptest! {
        /// The one-pass split gives `split_cells`' cells and `parse_cell`'s
        /// numbers, bit for bit, or hands the line to them.
        #[test]
        fn plain_lines_split_and_parse_as_the_general_path_does(
            cells in proptest::collection::vec(any_cell(), 1..12),
            tab in proptest::bool::ANY,
        ) {
            let delimiter = if tab { Delimiter::Tab } else { Delimiter::Comma };
            let line = cells.join(if tab { "\t" } else { "," });
            let mut fast = super::Cells::default();
            fast.split(&line, delimiter);
            let mut bounds = Vec::new();
            super::split_cells(&line, delimiter, &mut bounds);
            let general = super::Row { number: 3, text: &line, bounds: &bounds, numbers: None };
            let row = fast.row(3, &line);
            if fast.plain {
                proptest::prop_assert_eq!(&fast.bounds, &bounds);
                for column in 0..=bounds.len() {
                    let expected = general.number(column);
                    proptest::prop_assert!(expected.is_ok(), "{line:?}: plain, but {expected:?}");
                    proptest::prop_assert_eq!(
                        row.number(column).map(|v| v.map(f64::to_bits)),
                        expected.map(|v| v.map(f64::to_bits))
                    );
                }
            }
            let short = cells.iter().all(|c| c.is_empty() || super::short_decimal(c.as_bytes()).is_some());
            proptest::prop_assert_eq!(fast.plain, short, "{:?}", line);
        }
    }

    #[test]
    fn short_decimals_keep_signs_and_zeros() {
        for text in [
            "-0.0",
            "0",
            "-1234.567890",
            "+2.5",
            "007.250",
            ".5",
            "5.",
            "9007199254740992",
        ] {
            let short = super::short_decimal(text.as_bytes()).expect(text);
            assert_eq!(
                short.to_bits(),
                text.parse::<f64>().unwrap().to_bits(),
                "{text}"
            );
        }
        for text in [
            "",
            "-",
            ".",
            "1e3",
            "1.2.3",
            "nan",
            "9007199254740993",
            "0x10",
            "1,5",
        ] {
            assert_eq!(super::short_decimal(text.as_bytes()), None, "{text}");
        }
    }

    /// Rows of `i,2i` (increasing), a blank line every 97th, line `bad`
    /// holding a word and line `back` a value below the one before.
    fn long_text(lines: usize, bad: usize, back: usize) -> String {
        (1..=lines)
            .map(|n| match n {
                _ if n == bad => "7,seven\n".to_owned(),
                _ if n == back => "0,0\n".to_owned(),
                _ if n % 97 == 0 => ",\n".to_owned(),
                _ => format!("{n},{}.25\n", 2 * n),
            })
            .collect()
    }

    /// The reference: one line at a time, the rule in `accept`.
    fn sequential(text: &str) -> (Vec<(usize, f64)>, Option<TextProblem>) {
        let mut lines = TextLines::new(text.as_bytes());
        let mut out: Vec<(usize, f64)> = Vec::new();
        loop {
            let row = match lines.next_row(Delimiter::Comma) {
                Ok(Some(row)) => row,
                Ok(None) => return (out, None),
                Err(e) => return (out, Some(e)),
            };
            if row.is_blank() {
                continue;
            }
            let v = match row.required(1, "y") {
                Ok(v) => v,
                Err(e) => return (out, Some(e)),
            };
            if let Err(e) = super::check_time(row.number, v, out.last().map(|r| r.1)) {
                return (out, Some(e));
            }
            out.push((row.number, v));
        }
    }

    fn in_blocks(text: &str) -> (Vec<(usize, f64)>, Option<TextProblem>) {
        let mut lines = TextLines::new(text.as_bytes());
        let mut out: Vec<(usize, f64)> = Vec::new();
        let result = lines.parse_rest(
            Delimiter::Comma,
            1,
            |row, slot| {
                if row.is_blank() {
                    return Ok(false);
                }
                slot[0] = row.required(1, "y")?;
                Ok(true)
            },
            |line, values| {
                super::check_time(line, values[0], out.last().map(|r| r.1))?;
                out.push((line, values[0]));
                Ok(())
            },
        );
        (out, result.err())
    }

    #[test]
    fn blocks_on_every_core_give_the_rows_and_first_error_of_one_line_at_a_time() {
        // 60 000 lines (~0.8 MB: several blocks, many chunks); the word and
        // the step back in either order, in one chunk, across chunks and
        // blocks, at the first and last lines, or absent.
        let n = 60_000;
        assert!(long_text(n, 0, 0).len() > 2 * super::BLOCK_BYTES);
        for (bad, back) in [
            (0, 0),
            (1, 0),
            (n, 0),
            (0, n),
            (30_000, 50_000),
            (50_000, 30_000),
            (64, 65),
            (65, 64),
            (20_001, 20_002),
            (0, 2),
        ] {
            let text = long_text(n, bad, back);
            let (rows, error) = in_blocks(&text);
            let (expected_rows, expected_error) = sequential(&text);
            assert_eq!(error, expected_error, "word at {bad}, step back at {back}");
            assert_eq!(rows, expected_rows, "word at {bad}, step back at {back}");
            if bad == 0 && back == 0 {
                assert_eq!(rows.len(), n - n / 97);
            }
        }
    }

    #[test]
    fn text_that_is_not_utf8_names_its_line() {
        let mut lines = TextLines::new(&b"ok\n\xff\xfe\n"[..]);
        assert!(lines.next_row(Delimiter::Comma).is_ok());
        assert!(matches!(
            lines.next_row(Delimiter::Comma),
            Err(TextProblem::NotUtf8 { line: 2 })
        ));
    }
}
