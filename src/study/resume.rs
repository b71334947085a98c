//! A study CSV that survives interruption ([`ResultFile`]): rows are written
//! in input order and flushed one at a time; a rerun into the same file
//! keeps the rows already there whose inputs match the points at the same
//! positions, and simulates only the rest.
//!
//! Resume rule: the header must be this version's; a last line without its
//! newline (an interrupted write) is dropped; earlier rows are matched in
//! order against the points asked for — the first row whose input columns
//! (everything before `status`) differ from its point's, and every row after
//! it, is discarded (the file is truncated there) and simulated again.

use crate::physics::coefficients::Structure;
use crate::study::grid::Point;
use crate::study::row::{Row, RunInputs};
use crate::study::run::{Runner, run_in_order};
use csv::StringRecord;
use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::{self, Seek, SeekFrom, Write};
use std::path::Path;

/// Where the rows of a [`ResultFile`] come from: the [`Runner`] (or a
/// stand-in in tests).
pub trait RowSource: Sync {
    /// The row of a point with its input columns only.
    fn inputs(&self, p: &Point) -> Row;
    /// The full row of a point (simulated, or remembered).
    fn row(&self, p: &Point) -> Row;
    /// Remember a row read back from a file.
    fn remember(&self, row: &Row);
}

impl RowSource for Runner {
    fn inputs(&self, p: &Point) -> Row {
        Runner::inputs(self, p)
    }
    fn row(&self, p: &Point) -> Row {
        Runner::row(self, p)
    }
    fn remember(&self, row: &Row) {
        Runner::remember(self, row)
    }
}

/// What happened to one point of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Its row was already in the file.
    Reused,
    /// It was simulated (or taken from a figure run earlier in this process).
    Computed,
}

/// The CSV header: [`Row`]'s field names, in order.
pub fn header() -> StringRecord {
    let blank = Row::inputs(
        &Point::default(),
        &RunInputs {
            vehicle: String::new(),
            coefficients: String::new(),
            structure: Structure::Flat,
            step_s: 0.0,
        },
    );
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(&blank).expect("a row serialises");
    let bytes = w.into_inner().expect("writing to memory");
    first_record(&bytes).expect("the header is a record")
}

/// The number of input columns (those before `status`).
pub fn input_columns() -> usize {
    header()
        .iter()
        .position(|f| f == "status")
        .expect("a row has a status")
}

fn first_record(bytes: &[u8]) -> io::Result<StringRecord> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(bytes)
        .records()
        .next()
        .ok_or_else(|| io::Error::other("no record"))?
        .map_err(io::Error::other)
}

/// A row as CSV bytes (one line).
fn row_bytes(row: &Row) -> io::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.serialize(row).map_err(io::Error::other)?;
    w.into_inner().map_err(|e| io::Error::other(e.to_string()))
}

/// A row as a CSV record.
pub fn record(row: &Row) -> io::Result<StringRecord> {
    first_record(&row_bytes(row)?)
}

/// A complete row of an earlier run and the byte offset just after it.
#[derive(Debug, Clone, PartialEq)]
pub struct Earlier {
    pub record: StringRecord,
    pub end: u64,
}

/// What an earlier run left in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct EarlierContent {
    /// Offset after the header line; `None` when there is no complete header.
    pub header_end: Option<u64>,
    pub rows: Vec<Earlier>,
}

/// Parse an earlier run's bytes: the complete lines only (a last line
/// without its newline is an interrupted write). A header other than
/// `header` is an error: the file is not this study's.
pub fn parse_earlier(content: &[u8], header: &StringRecord) -> io::Result<EarlierContent> {
    let complete = content
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(&content[..complete]);
    let mut records = Vec::new();
    for r in reader.records() {
        let r = r.map_err(io::Error::other)?;
        let start = r.position().map_or(0, |p| p.byte());
        records.push((start, r));
    }
    let Some((_, first)) = records.first() else {
        return Ok(EarlierContent {
            header_end: None,
            rows: Vec::new(),
        });
    };
    if first != header {
        return Err(io::Error::other(
            "its header is not this version's study columns; move it away or use another --out",
        ));
    }
    let ends: Vec<u64> = records
        .iter()
        .skip(1)
        .map(|(start, _)| *start)
        .chain(std::iter::once(complete as u64))
        .collect();
    let rows = records
        .into_iter()
        .skip(1)
        .zip(ends.iter().skip(1))
        .map(|((_, record), &end)| Earlier { record, end })
        .collect();
    Ok(EarlierContent {
        header_end: Some(ends[0]),
        rows,
    })
}

/// One study CSV, opened for a run that may resume an earlier one.
pub struct ResultFile {
    file: File,
    header: StringRecord,
    inputs: usize,
    /// Earlier rows not yet matched to a point.
    pending: VecDeque<Earlier>,
    /// Offset after the header and the rows kept so far; `None`: no header yet.
    kept_end: Option<u64>,
    /// The file has been cut at `kept_end` and new rows go after it.
    settled: bool,
    reused: usize,
}

impl ResultFile {
    /// Open (or create) `path`, reading what an earlier run left there.
    pub fn open(path: &Path) -> io::Result<ResultFile> {
        let with_path = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(with_path)?;
        let content = std::fs::read(path).map_err(with_path)?;
        let header = header();
        let earlier = parse_earlier(&content, &header).map_err(with_path)?;
        Ok(ResultFile {
            file,
            header,
            inputs: input_columns(),
            pending: earlier.rows.into(),
            kept_end: earlier.header_end,
            settled: false,
            reused: 0,
        })
    }

    /// Rows taken from the file so far.
    pub fn reused(&self) -> usize {
        self.reused
    }

    /// The rows of `points`, in order: each earlier row that matches its
    /// point is reused (and given to the runner's memory), the rest are
    /// simulated in parallel and appended as they complete in order.
    pub fn run(
        &mut self,
        points: &[Point],
        runner: &dyn RowSource,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> io::Result<Vec<Row>> {
        let mut rows = Vec::with_capacity(points.len());
        while rows.len() < points.len() {
            let expected = record(&runner.inputs(&points[rows.len()]))?;
            let Some(front) = self.pending.front() else {
                break;
            };
            if !self.same_inputs(&front.record, &expected) {
                break;
            }
            let row: Row = front
                .record
                .deserialize(Some(&self.header))
                .map_err(io::Error::other)?;
            runner.remember(&row);
            self.kept_end = Some(front.end);
            self.pending.pop_front();
            self.reused += 1;
            progress(Progress::Reused);
            rows.push(row);
        }
        let rest = &points[rows.len()..];
        if rest.is_empty() {
            return Ok(rows);
        }
        self.settle()?;
        run_in_order(
            rest,
            |p| runner.row(p),
            |_, row| {
                self.append(&row)?;
                progress(Progress::Computed);
                rows.push(row);
                Ok::<(), io::Error>(())
            },
        )?;
        Ok(rows)
    }

    /// Cut off earlier rows no point matched (a smaller or changed grid).
    pub fn finish(mut self) -> io::Result<()> {
        self.settle()
    }

    fn same_inputs(&self, a: &StringRecord, b: &StringRecord) -> bool {
        a.len() == b.len() && (0..self.inputs).all(|i| a.get(i) == b.get(i))
    }

    /// Drop the unmatched earlier rows, cut the file after the kept ones
    /// and write the header if there is none.
    fn settle(&mut self) -> io::Result<()> {
        if self.settled {
            return Ok(());
        }
        self.pending.clear();
        let end = self.kept_end.unwrap_or(0);
        self.file.set_len(end)?;
        self.file.seek(SeekFrom::Start(end))?;
        if self.kept_end.is_none() {
            let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
            w.write_record(&self.header).map_err(io::Error::other)?;
            let bytes = w
                .into_inner()
                .map_err(|e| io::Error::other(e.to_string()))?;
            self.file.write_all(&bytes)?;
        }
        self.settled = true;
        Ok(())
    }

    fn append(&mut self, row: &Row) -> io::Result<()> {
        self.file.write_all(&row_bytes(row)?)?;
        self.file.flush()
    }
}

/// Read every row of a study CSV (complete lines only).
pub fn read_rows(path: &Path) -> io::Result<Vec<Row>> {
    let header = header();
    let content = std::fs::read(path)?;
    parse_earlier(&content, &header)?
        .rows
        .iter()
        .map(|e| {
            e.record
                .deserialize(Some(&header))
                .map_err(io::Error::other)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::grid::{Axis, GridSpec, Parameter};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A stand-in for the simulation: D_max = ψ/100, counting calls.
    struct Fake {
        calls: AtomicUsize,
    }

    impl Fake {
        fn new() -> Self {
            Fake {
                calls: AtomicUsize::new(0),
            }
        }
    }

    impl RowSource for Fake {
        fn inputs(&self, p: &Point) -> Row {
            Row::inputs(
                p,
                &RunInputs {
                    vehicle: "car, \"quoted\"".into(),
                    coefficients: "set".into(),
                    structure: Structure::Flat,
                    step_s: 1e-3,
                },
            )
        }
        fn row(&self, p: &Point) -> Row {
            self.calls.fetch_add(1, Ordering::SeqCst);
            let mut r = self.inputs(p);
            r.status = crate::study::row::OK.into();
            r.d_max = Some(p.psi_deg / 100.0);
            r.lift_off = Some(false);
            r
        }
        fn remember(&self, _: &Row) {}
    }

    fn points(to: f64) -> Vec<Point> {
        GridSpec {
            name: "t".into(),
            base: Point::default(),
            axes: vec![Axis::range(Parameter::PsiDeg, 0.0, to, 10.0)],
        }
        .points()
        .unwrap()
    }

    fn run(path: &Path, points: &[Point], source: &Fake) -> Vec<Row> {
        let mut f = ResultFile::open(path).unwrap();
        let rows = f.run(points, source, &|_| {}).unwrap();
        f.finish().unwrap();
        rows
    }

    /// The header starts with the inputs and ends with the results;
    /// `status` separates them.
    #[test]
    fn header_lists_inputs_then_results() {
        let h = header();
        assert_eq!(h.get(0), Some("model"));
        assert_eq!(h.get(input_columns()), Some("status"));
        assert_eq!(h.get(input_columns() - 1), Some("step_s"));
        assert_eq!(h.iter().next_back(), Some("steps"));
    }

    /// A last line without its newline is dropped; complete rows are kept
    /// with the offset after each.
    #[test]
    fn partial_last_line_is_dropped() {
        let h = header();
        let mut bytes = row_bytes_of_header(&h);
        let header_len = bytes.len() as u64;
        let row = Fake::new().row(&Point::default());
        bytes.extend(row_bytes(&row).unwrap());
        let full = bytes.len() as u64;
        bytes.extend(b"burgers_rott,40.0,3");
        let e = parse_earlier(&bytes, &h).unwrap();
        assert_eq!(e.header_end, Some(header_len));
        assert_eq!(e.rows.len(), 1);
        assert_eq!(e.rows[0].end, full);
        assert_eq!(
            parse_earlier(b"model,core_ra", &h).unwrap(),
            EarlierContent {
                header_end: None,
                rows: vec![]
            }
        );
        assert!(parse_earlier(b"a,b\n1,2\n", &h).is_err());
    }

    fn row_bytes_of_header(h: &StringRecord) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(h).unwrap();
        w.into_inner().unwrap()
    }

    /// Interrupted mid-row, a rerun simulates only the missing points and
    /// leaves the same bytes as an uninterrupted run; a rerun of a complete
    /// file simulates nothing; rows read back equal the rows returned.
    #[test]
    fn resume_continues_an_interrupted_file() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
        let pts = points(90.0);
        let whole = run(&a, &pts, &Fake::new());
        let reference = std::fs::read(&a).unwrap();
        assert_eq!(read_rows(&a).unwrap(), whole);

        // keep the header, three rows and half of the fourth
        let text = String::from_utf8(reference.clone()).unwrap();
        let cut: usize = text
            .split_inclusive('\n')
            .take(4)
            .map(str::len)
            .sum::<usize>()
            + 9;
        std::fs::write(&b, &reference[..cut]).unwrap();
        let fake = Fake::new();
        let rows = run(&b, &pts, &fake);
        assert_eq!(fake.calls.load(Ordering::SeqCst), pts.len() - 3);
        assert_eq!(rows, whole);
        assert_eq!(std::fs::read(&b).unwrap(), reference);

        let fake = Fake::new();
        let mut f = ResultFile::open(&b).unwrap();
        f.run(&pts, &fake, &|_| {}).unwrap();
        assert_eq!(f.reused(), pts.len());
        f.finish().unwrap();
        assert_eq!(fake.calls.load(Ordering::SeqCst), 0);
        assert_eq!(std::fs::read(&b).unwrap(), reference);
    }

    /// Rows from the first differing input on are simulated again, and rows
    /// beyond a smaller grid are cut off.
    #[test]
    fn changed_inputs_are_simulated_again() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.csv");
        let pts = points(50.0);
        run(&path, &pts, &Fake::new());

        let mut changed = pts.clone();
        changed[2].c_t = 0.45;
        let fake = Fake::new();
        let rows = run(&path, &changed, &fake);
        assert_eq!(fake.calls.load(Ordering::SeqCst), pts.len() - 2);
        assert_eq!(rows[2].c_t, 0.45);
        assert_eq!(read_rows(&path).unwrap(), rows);

        let fake = Fake::new();
        run(&path, &changed[..3], &fake);
        assert_eq!(fake.calls.load(Ordering::SeqCst), 0);
        assert_eq!(read_rows(&path).unwrap().len(), 3);
    }
}
