//! The sweep's CSV, opened for a resume: locked against a second writer,
//! refused unless it is a sweep CSV of these columns, and repaired at its end.
//!
//! - **Lock.** An exclusive advisory lock (`File::try_lock`) on the output for
//!   as long as the sweep runs; a second `larson sweep` on the same file is
//!   refused at once, naming the file.
//! - **Header.** An empty or new file gets the header; any other file must
//!   start with exactly [`super::header`], or it is refused untouched.
//! - **A torn last line.** A crash mid-write can leave a last line without its
//!   line end, or garbage (NUL padding). That line is cut from the file and
//!   appended, as it was, to `FILE.csv.torn` beside it, and its run is done
//!   again: the next row never lands glued to a fragment.
//! - **Any other bad line** is an error naming its line: only the end of a
//!   file can be torn by a crash.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::{header, Row};
use crate::error::{Error, Result};

/// The last line a resume cut from the file, and where it went.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetAside {
    /// The line as it was (lossily decoded).
    pub fragment: String,
    /// The file it was appended to.
    pub path: PathBuf,
}

/// A sweep CSV open for appending, locked, with the rows it already held.
#[derive(Debug)]
pub struct SweepFile {
    /// The open, locked file, positioned at its end.
    pub file: File,
    /// The rows read (every line after the header, in file order).
    pub rows: Vec<Row>,
    /// The torn last line that was cut, if any.
    pub set_aside: Option<SetAside>,
}

fn fail(path: &Path, message: impl Into<String>) -> Error {
    Error::SweepCsv {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl SweepFile {
    /// Opens (creating) `path`, takes the lock, checks the header, cuts a
    /// torn last line and reads the rows.
    pub fn open(path: &Path) -> Result<Self> {
        let io = |source: std::io::Error| Error::Io {
            path: path.to_path_buf(),
            error: source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(fail(
                    path,
                    "another larson sweep is writing this file (it holds its lock): \
                     wait for it to finish, or give this one another --out",
                ))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let expected = header();
        if bytes.is_empty() {
            writeln!(file, "{expected}").map_err(io)?;
            return Ok(Self {
                file,
                rows: Vec::new(),
                set_aside: None,
            });
        }
        let first_end = bytes.iter().position(|&b| b == b'\n');
        let first = String::from_utf8_lossy(&bytes[..first_end.unwrap_or(bytes.len())]);
        if first.trim_end_matches('\r') != expected {
            if let Some(missing) = legacy_columns(first.trim_end_matches('\r')) {
                return Err(fail(
                    path,
                    format!(
                        "written by an older larson, without the column(s) {}: its rows still \
                         read (`larson sweep merge` takes them, at min-particles 3, f = 0.60, the union pair rule, full merged pressure, global time steps and eta = 0.05 where those columns are missing, and no bound-system counts), \
                         but new rows cannot be appended to it; rewrite it with the columns by \
                         `larson sweep merge {} --out NEW.csv` and resume NEW.csv, or give --out a new file",
                        missing.join(", "),
                        path.display()
                    ),
                ));
            }
            let shown: String = first.chars().take(80).collect();
            return Err(fail(
                path,
                format!(
                    "not a sweep CSV of these columns: its first line is '{shown}'; \
                     a sweep CSV starts '{expected}' (give --out a new file)"
                ),
            ));
        }
        let body_start = first_end.map_or(bytes.len(), |i| i + 1);
        let mut set_aside = None;
        let (rows, keep) = parse(&bytes, body_start, path)?;
        if keep < bytes.len() {
            let fragment = String::from_utf8_lossy(&bytes[keep..])
                .trim_end_matches('\n')
                .to_string();
            let torn = torn_path(path);
            let mut aside = OpenOptions::new()
                .create(true)
                .append(true)
                .open(&torn)
                .map_err(|source| Error::Io {
                    path: torn.clone(),
                    error: source,
                })?;
            aside
                .write_all(&bytes[keep..])
                .and_then(|_| {
                    if bytes.last() == Some(&b'\n') {
                        Ok(())
                    } else {
                        aside.write_all(b"\n")
                    }
                })
                .map_err(|source| Error::Io {
                    path: torn.clone(),
                    error: source,
                })?;
            file.set_len(keep as u64).map_err(io)?;
            file.seek(SeekFrom::End(0)).map_err(io)?;
            set_aside = Some(SetAside {
                fragment,
                path: torn,
            });
        }
        Ok(Self {
            file,
            rows,
            set_aside,
        })
    }
}

/// The columns an older sweep CSV's header lacks, if it is one: the header
/// is today's with only columns that have a legacy default left out
/// (`min_particles`, `pressure_calibration`, `pair_rule`, `merged_pressure`,
/// `capture_radius`, `min_jeans_fraction`, `time_steps`, `eta`;
/// the bound-system columns, empty when missing).
fn legacy_columns(first: &str) -> Option<Vec<&'static str>> {
    const DEFAULTED: [&str; 11] = [
        "min_particles",
        "pressure_calibration",
        "pair_rule",
        "merged_pressure",
        "capture_radius",
        "min_jeans_fraction",
        "time_steps",
        "eta",
        "binaries",
        "multiplicity",
        "binary_fraction",
    ];
    let expected = header();
    let have: Vec<&str> = first.split(',').collect();
    let kept: Vec<&str> = expected.split(',').filter(|c| have.contains(c)).collect();
    let missing: Vec<&'static str> = DEFAULTED
        .into_iter()
        .filter(|c| !have.contains(c))
        .collect();
    (!missing.is_empty()
        && kept == have
        && kept.len() + missing.len() == expected.split(',').count())
    .then_some(missing)
}

/// `FILE.csv` → `FILE.csv.torn`.
pub fn torn_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".torn");
    PathBuf::from(name)
}

/// The rows of `bytes[start..]`, one a line, and the offset up to which the
/// file is whole: everything, or the start of a last line that is torn (no
/// line end) or does not parse. A bad line before the last is an error.
fn parse(bytes: &[u8], start: usize, path: &Path) -> Result<(Vec<Row>, usize)> {
    let columns = csv::StringRecord::from(header().split(',').collect::<Vec<_>>());
    let mut rows = Vec::new();
    let mut at = start;
    let mut line_no = 2;
    while at < bytes.len() {
        let end = bytes[at..].iter().position(|&b| b == b'\n').map(|i| at + i);
        let line = &bytes[at..end.unwrap_or(bytes.len())];
        let last = end.is_none_or(|e| e + 1 >= bytes.len());
        let parsed = if end.is_none() {
            None
        } else {
            parse_row(line, &columns)
        };
        match parsed {
            Some(row) => rows.push(row),
            None if last => return Ok((rows, at)),
            None if line.iter().all(|b| b.is_ascii_whitespace()) => {}
            None => {
                return Err(fail(
                    path,
                    format!(
                        "line {line_no} is not a sweep row: '{}'",
                        String::from_utf8_lossy(line)
                            .chars()
                            .take(80)
                            .collect::<String>()
                    ),
                ))
            }
        }
        at = end.map_or(bytes.len(), |e| e + 1);
        line_no += 1;
    }
    Ok((rows, bytes.len()))
}

/// One line as a row of these `columns`, or `None`.
fn parse_row(line: &[u8], columns: &csv::StringRecord) -> Option<Row> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line);
    let record = reader.records().next()?.ok()?;
    let row: Row = record.deserialize(Some(columns)).ok()?;
    row.check().ok().map(|_| row)
}
